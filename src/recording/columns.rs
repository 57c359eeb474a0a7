//! The Arrow columns of a tree entity, built directly (no per-node
//! archetype objects): the edges as a `LineStrips3D` strips column, the
//! automaton states as its class ids, and the nodes' data as one struct
//! column, `node` (`id`, `parent`, `cost`, `label`, and `phase` among the
//! finished trees), which the viewer's hover card shows.

use std::sync::Arc;

use rerun::external::arrow::array::{
    ArrayRef, DictionaryArray, FixedSizeListArray, Float32Array, Float64Array, ListArray,
    StringArray, StructArray, UInt8Array, UInt16Array, UInt32Array,
};
use rerun::external::arrow::buffer::OffsetBuffer;
use rerun::external::arrow::datatypes::{DataType, Field, FieldRef, UInt8Type, UInt16Type};
use rerun::{ComponentDescriptor, Loggable as _, SerializedComponentBatch};

/// A node without a parent (the root), in [`MNode::parent`].
pub(crate) const NONE: u32 = u32::MAX;

/// A tree node as the recorder logs it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct MNode {
    /// Its position.
    pub point: [f64; 2],
    /// Its automaton state.
    pub state: u32,
    /// Its letter (the region label's index; 0 outside every region).
    pub letter: u32,
    /// Its parent, [`NONE`] for the root.
    pub parent: u32,
    /// Its cost from the root.
    pub cost: f64,
}

impl MNode {
    /// A planner's tree node as the recorder logs it.
    pub fn of(n: &crate::tree::Node) -> MNode {
        MNode {
            point: [n.point.x, n.point.y],
            state: n.state as u32,
            letter: n.letter as u32,
            parent: n.parent.map_or(NONE, |p| p as u32),
            cost: n.cost,
        }
    }
}

/// One node of a tree entity's row, as [`Columns::nodes`] logs it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct NodeRow {
    /// Its id in its tree.
    pub id: u32,
    /// Its parent's point (its own for the root): where its edge starts.
    pub from: [f64; 2],
    /// The node's data.
    pub node: MNode,
    /// The index of its tree's phase name (finished trees), else 0.
    pub part: u16,
}

/// Cached Arrow pieces of the tree's columns.
#[derive(Debug)]
pub(crate) struct Columns {
    strip_item_field: FieldRef,
    strip_point_field: FieldRef,
    /// `LineStrips3D:strips`.
    pub d_strips: ComponentDescriptor,
    /// `LineStrips3D:class_ids`.
    pub d_strip_classes: ComponentDescriptor,
    /// One struct column per node (`id`, `parent`, `cost`, `label`, and
    /// `phase` among the finished trees): the viewer's hover card shows an
    /// instance's data only for at most 3 per-instance components (strips,
    /// class ids, this), so the node's data is one of them.
    pub d_node: ComponentDescriptor,
    node_fields: [FieldRef; 5],
}

/// The fields of the tree nodes' struct component `node`: `id`, `parent`
/// (null for a root), `cost`, `label` (dictionary-coded), `phase` (finished
/// trees only, dictionary-coded).
pub(crate) fn node_fields() -> [FieldRef; 5] {
    [
        Arc::new(Field::new("id", DataType::UInt32, false)),
        Arc::new(Field::new("parent", DataType::UInt32, true)),
        Arc::new(Field::new("cost", DataType::Float64, false)),
        Arc::new(Field::new_dictionary(
            "label",
            DataType::UInt8,
            DataType::Utf8,
            false,
        )),
        Arc::new(Field::new_dictionary(
            "phase",
            DataType::UInt16,
            DataType::Utf8,
            false,
        )),
    ]
}

/// The Arrow field of the items of a fixed-size-list datatype.
fn fixed_item_field(dt: &DataType) -> Option<FieldRef> {
    match dt {
        DataType::FixedSizeList(f, 3) => Some(f.clone()),
        _ => None,
    }
}

impl Columns {
    /// The pieces, or `None` if Rerun's line-strip datatypes are not the
    /// ones this code builds.
    pub fn new() -> Option<Columns> {
        let DataType::List(strip_item_field) = rerun::components::LineStrip3D::arrow_datatype()
        else {
            return None;
        };
        let strip_point_field = fixed_item_field(strip_item_field.data_type())?;
        if rerun::components::ClassId::arrow_datatype() != DataType::UInt16 {
            return None;
        }
        Some(Columns {
            strip_item_field,
            strip_point_field,
            d_strips: rerun::LineStrips3D::descriptor_strips(),
            d_strip_classes: rerun::LineStrips3D::descriptor_class_ids(),
            d_node: ComponentDescriptor::partial("node"),
            node_fields: node_fields(),
        })
    }

    /// The columns of `rows`, in one row of an entity: the edges to the
    /// nodes' parents at height `z` (a root's edge is the point itself), the
    /// automaton states as class ids (the annotation context gives the
    /// colour, and the state's name on hover), and `node`: id, parent, cost,
    /// the region label (`props[letter - 1]`, `none` for letter 0), and,
    /// with `phases` (the finished trees), the phase name of each node's
    /// tree (`phases[part]`). Fails (with why) when a column cannot be built.
    pub fn nodes(
        &self,
        z: f32,
        rows: &[NodeRow],
        phases: Option<&[&str]>,
        props: &[String],
    ) -> Result<[SerializedComponentBatch; 3], String> {
        let strip_values = FixedSizeListArray::new(
            self.strip_point_field.clone(),
            3,
            Arc::new(Float32Array::from_iter_values(rows.iter().flat_map(|r| {
                let (a, b) = (r.from, r.node.point);
                [a[0] as f32, a[1] as f32, z, b[0] as f32, b[1] as f32, z]
            }))),
            None,
        );
        let strips = ListArray::new(
            self.strip_item_field.clone(),
            OffsetBuffer::from_lengths(std::iter::repeat_n(2, rows.len())),
            Arc::new(strip_values),
            None,
        );
        let classes: ArrayRef = Arc::new(UInt16Array::from_iter_values(
            rows.iter()
                .map(|r| r.node.state.min(u16::MAX as u32) as u16),
        ));
        // The region label as the log names it ("none" outside every region
        // of the formula): one region numbering everywhere. Dictionary-coded:
        // the key is the letter (one byte a node), the values the names.
        let mut names = vec!["none"];
        names.extend(props.iter().map(String::as_str));
        let labels = DictionaryArray::<UInt8Type>::try_new(
            UInt8Array::from_iter_values(rows.iter().map(|r| r.node.letter.min(255) as u8)),
            Arc::new(StringArray::from(names)),
        )
        .map_err(|e| format!("tree node labels: {e}"))?;
        let mut fields = self.node_fields[..4].to_vec();
        let mut columns: Vec<ArrayRef> = vec![
            Arc::new(UInt32Array::from_iter_values(rows.iter().map(|r| r.id))),
            Arc::new(UInt32Array::from_iter(
                rows.iter()
                    .map(|r| (r.node.parent != NONE).then_some(r.node.parent)),
            )),
            Arc::new(Float64Array::from_iter_values(
                rows.iter().map(|r| r.node.cost),
            )),
            Arc::new(labels),
        ];
        if let Some(phases) = phases {
            // The finished trees' phases, dictionary-coded by tree.
            fields.push(self.node_fields[4].clone());
            if rows.iter().any(|r| r.part as usize >= phases.len()) {
                return Err("a node of an unnamed tree".to_string());
            }
            let phases = DictionaryArray::<UInt16Type>::try_new(
                UInt16Array::from_iter_values(rows.iter().map(|r| r.part)),
                Arc::new(StringArray::from(phases.to_vec())),
            )
            .map_err(|e| format!("tree node phases: {e}"))?;
            columns.push(Arc::new(phases));
        }
        let node = StructArray::try_new(fields.into(), columns, None)
            .map_err(|e| format!("tree node columns: {e}"))?;
        Ok([
            SerializedComponentBatch::new(Arc::new(strips), self.d_strips.clone()),
            SerializedComponentBatch::new(classes, self.d_strip_classes.clone()),
            SerializedComponentBatch::new(Arc::new(node), self.d_node.clone()),
        ])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rerun::external::arrow::array::Array as _;

    fn row(id: u32, from: f64, x: f64, parent: u32, cost: f64) -> NodeRow {
        NodeRow {
            id,
            from: [from, 0.5],
            node: MNode {
                point: [x, 0.5],
                state: 1,
                letter: 1,
                parent,
                cost,
            },
            part: 0,
        }
    }

    #[test]
    fn one_row_with_edges_from_the_parents() {
        let c = Columns::new().expect("rerun's datatypes");
        let rows = [row(1, 0.0, 0.5, 0, 0.5), row(2, 0.5, 1.0, 1, 1.0)];
        let props = vec!["l1".to_string()];
        let [strips, classes, data] = c.nodes(0.0, &rows, None, &props).unwrap();
        assert_eq!(strips.array.len(), 2);
        assert_eq!(classes.array.len(), 2);
        let data = data.array.as_any().downcast_ref::<StructArray>().unwrap();
        assert_eq!(data.num_columns(), 4, "no phase without phase names");
        let ids = data
            .column(0)
            .as_any()
            .downcast_ref::<UInt32Array>()
            .unwrap();
        assert_eq!(ids.values().to_vec(), vec![1, 2]);
        let strips = strips.array.as_any().downcast_ref::<ListArray>().unwrap();
        let first = strips.value(0);
        let pts = first.as_any().downcast_ref::<FixedSizeListArray>().unwrap();
        let xs = pts
            .values()
            .as_any()
            .downcast_ref::<Float32Array>()
            .unwrap();
        assert_eq!(xs.values()[0], 0.0, "edge of #1 starts at its parent");
        assert_eq!(xs.values()[3], 0.5, "and ends at #1");
        // Finished trees name their phase; a node of an unnamed tree is an error.
        let [_, _, data] = c.nodes(0.0, &rows, Some(&["prefix"]), &props).unwrap();
        let data = data.array.as_any().downcast_ref::<StructArray>().unwrap();
        assert_eq!(data.num_columns(), 5);
        let mut other = rows;
        other[1].part = 1;
        assert!(c.nodes(0.0, &other, Some(&["prefix"]), &props).is_err());
    }
}
