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

/// Nodes `lo..hi` of a node list (by id: the growing tree's or a finished
/// tree's copy) and the list's phase name when the entity holds several
/// trees (the finished trees).
pub(crate) type Part<'a> = (
    &'a dyn Fn(usize) -> Option<MNode>,
    usize,
    usize,
    Option<&'a str>,
);

/// Cached Arrow pieces of the tree's columns.
#[derive(Debug)]
pub(crate) struct Columns {
    strip_item_field: FieldRef,
    strip_point_field: FieldRef,
    d_strips: ComponentDescriptor,
    d_strip_classes: ComponentDescriptor,
    /// One struct column per node (`id`, `parent`, `cost`, `label`, and
    /// `phase` among the finished trees): the viewer's hover card shows an
    /// instance's data only for at most 3 per-instance components (strips,
    /// class ids, this), so the node's data is one of them.
    d_node: ComponentDescriptor,
    node_fields: [FieldRef; 5],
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
            node_fields: [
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
            ],
        })
    }

    /// The columns of nodes `lo..hi` of each part, in one row: the edges to
    /// their parents at height `z` (a root's edge is the point itself), the
    /// automaton states as class ids (the annotation context gives the
    /// colour, and the state's name on hover), and `node`: id, parent, cost,
    /// the region label (`props[letter - 1]`, `none` for letter 0), and the
    /// part's phase when a part has one (finished trees). Fails (with why)
    /// when a node of a part is missing or a column cannot be built.
    pub fn nodes(
        &self,
        z: f32,
        parts: &[Part<'_>],
        props: &[String],
    ) -> Result<[SerializedComponentBatch; 3], String> {
        // Every node of a part is there (parts come from the tree or its
        // copy, `lo..hi` within it): a missing one would shift the columns.
        if parts
            .iter()
            .any(|&(get, lo, hi, _)| (lo..hi).any(|i| get(i).is_none()))
        {
            return Err("a node to log is missing".to_string());
        }
        let count: usize = parts.iter().map(|p| p.2 - p.1).sum();
        let nodes = || {
            parts.iter().flat_map(|&(get, lo, hi, _)| {
                (lo..hi).filter_map(move |i| get(i).map(|n| (get, n)))
            })
        };
        let strip_values = FixedSizeListArray::new(
            self.strip_point_field.clone(),
            3,
            Arc::new(Float32Array::from_iter_values(nodes().flat_map(
                |(get, n)| {
                    let from = get(n.parent as usize).map_or(n.point, |p| p.point);
                    [
                        from[0] as f32,
                        from[1] as f32,
                        z,
                        n.point[0] as f32,
                        n.point[1] as f32,
                        z,
                    ]
                },
            ))),
            None,
        );
        let strips = ListArray::new(
            self.strip_item_field.clone(),
            OffsetBuffer::from_lengths(std::iter::repeat_n(2, count)),
            Arc::new(strip_values),
            None,
        );
        let classes: ArrayRef = Arc::new(UInt16Array::from_iter_values(
            nodes().map(|(_, n)| n.state.min(u16::MAX as u32) as u16),
        ));
        let ids = parts
            .iter()
            .flat_map(|&(_, lo, hi, _)| lo as u32..hi as u32);
        // The region label as the log names it ("none" outside every region
        // of the formula): one region numbering everywhere. Dictionary-coded:
        // the key is the letter (one byte a node), the values the names.
        let mut names = vec!["none"];
        names.extend(props.iter().map(String::as_str));
        let labels = DictionaryArray::<UInt8Type>::try_new(
            UInt8Array::from_iter_values(nodes().map(|(_, n)| n.letter.min(255) as u8)),
            Arc::new(StringArray::from(names)),
        )
        .map_err(|e| format!("tree node labels: {e}"))?;
        let mut fields = self.node_fields[..4].to_vec();
        let mut columns: Vec<ArrayRef> = vec![
            Arc::new(UInt32Array::from_iter_values(ids)),
            Arc::new(UInt32Array::from_iter(
                nodes().map(|(_, n)| (n.parent != NONE).then_some(n.parent)),
            )),
            Arc::new(Float64Array::from_iter_values(nodes().map(|(_, n)| n.cost))),
            Arc::new(labels),
        ];
        if parts.iter().any(|p| p.3.is_some()) {
            // The finished trees' phases, dictionary-coded by part.
            fields.push(self.node_fields[4].clone());
            let keys = parts
                .iter()
                .enumerate()
                .flat_map(|(k, &(_, lo, hi, _))| std::iter::repeat_n(k as u16, hi - lo));
            let values: Vec<&str> = parts.iter().map(|p| p.3.unwrap_or("")).collect();
            let phases = DictionaryArray::<UInt16Type>::try_new(
                UInt16Array::from_iter_values(keys),
                Arc::new(StringArray::from(values)),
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

    fn node(x: f64, parent: u32, cost: f64) -> MNode {
        MNode {
            point: [x, 0.5],
            state: 1,
            letter: 1,
            parent,
            cost,
        }
    }

    #[test]
    fn one_row_per_part_with_edges_from_the_parents() {
        let c = Columns::new().expect("rerun's datatypes");
        let list = [node(0.0, NONE, 0.0), node(0.5, 0, 0.5), node(1.0, 1, 1.0)];
        let get = |i: usize| list.get(i).copied();
        let props = vec!["l1".to_string()];
        let [strips, classes, data] = c.nodes(0.0, &[(&get, 1, 3, None)], &props).unwrap();
        assert_eq!(strips.array.len(), 2);
        assert_eq!(classes.array.len(), 2);
        let data = data.array.as_any().downcast_ref::<StructArray>().unwrap();
        assert_eq!(
            data.num_columns(),
            4,
            "no phase without parts that have one"
        );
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
        assert_eq!(xs.values()[0], 0.0, "edge of #1 starts at its parent #0");
        assert_eq!(xs.values()[3], 0.5, "and ends at #1");
        // Finished trees name their phase; a missing node is an error.
        let [_, _, data] = c
            .nodes(0.0, &[(&get, 0, 3, Some("prefix"))], &props)
            .unwrap();
        let data = data.array.as_any().downcast_ref::<StructArray>().unwrap();
        assert_eq!(data.num_columns(), 5);
        assert!(c.nodes(0.0, &[(&get, 0, 4, None)], &props).is_err());
    }
}
