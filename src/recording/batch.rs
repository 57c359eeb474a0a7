//! [`Batch`]: one entity's rows not sent yet, kept as columns (flat vectors
//! of plain values, one per component) and turned into one Rerun chunk when
//! they are sent.
//!
//! A row written through [`RowWriter`] costs a few vector pushes: no
//! archetype object, no Arrow array per row, no concatenation when the
//! chunk is built (Rerun's own path serializes each row's components into
//! arrays of their own, then concatenates them into the chunk's columns,
//! which cost the recorder more than the planner's whole iteration). The
//! columns have Rerun's datatypes for the components: each kind of values
//! serves the components named at its variant, and [`Batch::into_chunk`]
//! checks the datatype Rerun gives that component type; a row that does not write a
//! component the batch has holds a null there (not logged in that row), as
//! in a chunk built row by row. `tests` compares the two ways.

use std::sync::Arc;

use rerun::external::arrow::array::{
    Array, ArrayRef, BooleanArray, DictionaryArray, FixedSizeListArray, Float32Array, Float64Array,
    ListArray, StringArray, StructArray, UInt8Array, UInt16Array, UInt32Array,
};
use rerun::external::arrow::buffer::{NullBuffer, OffsetBuffer, ScalarBuffer};
use rerun::external::arrow::datatypes::{DataType, Field, FieldRef, UInt8Type};
use rerun::log::{Chunk, ChunkId, RowId, TimeColumn};
use rerun::time::Timeline;
use rerun::{ComponentDescriptor, EntityPath, Loggable};

/// The values of one component over a batch's rows, flattened.
#[derive(Debug, Clone)]
enum Values {
    /// `Float64` (scalars: `components::Scalar`).
    F64(Vec<f64>),
    /// `Float32` (radii: `components::Radius`).
    F32(Vec<f32>),
    /// `UInt32` (colours: `components::Color`).
    U32(Vec<u32>),
    /// `UInt16` (class ids: `components::ClassId`).
    U16(Vec<u16>),
    /// `Boolean` (`components::ShowLabels`).
    Bool(Vec<bool>),
    /// A fixed-size list of three `Float32` (positions:
    /// `components::Position3D`).
    Vec3(Vec<f32>),
    /// `Utf8` (`components::Text`, and the other string components:
    /// media type, log level): the strings' bytes and where each ends.
    Utf8 { bytes: Vec<u8>, ends: Vec<i32> },
    /// A list of three-`Float32` points (`components::LineStrip3D`): the
    /// points, and where each strip ends (in points).
    Strips { xyz: Vec<f32>, ends: Vec<i32> },
    /// The tree nodes' struct (`node`: id, parent, cost, label).
    Nodes(NodeValues),
}

/// The columns of the tree nodes' struct component (see
/// `columns::Columns::nodes`, which builds one row of it).
#[derive(Debug, Clone, Default)]
pub(crate) struct NodeValues {
    ids: Vec<u32>,
    parents: Vec<u32>,
    costs: Vec<f64>,
    letters: Vec<u8>,
    /// The label dictionary: `none`, then the formula's regions.
    names: Option<Arc<StringArray>>,
}

impl Values {
    /// The number of instances held.
    fn len(&self) -> usize {
        match self {
            Values::F64(v) => v.len(),
            Values::F32(v) => v.len(),
            Values::U32(v) => v.len(),
            Values::U16(v) => v.len(),
            Values::Bool(v) => v.len(),
            Values::Vec3(v) => v.len() / 3,
            Values::Utf8 { ends, .. } | Values::Strips { ends, .. } => ends.len(),
            Values::Nodes(n) => n.ids.len(),
        }
    }

    /// About how many bytes the values take.
    fn bytes(&self) -> usize {
        match self {
            Values::F64(v) => v.len() * 8,
            Values::F32(v) | Values::Vec3(v) => v.len() * 4,
            Values::U32(v) => v.len() * 4,
            Values::U16(v) => v.len() * 2,
            Values::Bool(v) => v.len(),
            Values::Utf8 { bytes, ends } => bytes.len() + ends.len() * 4,
            Values::Strips { xyz, ends } => xyz.len() * 4 + ends.len() * 4,
            Values::Nodes(n) => n.ids.len() * 17,
        }
    }
}

/// One component's column: its descriptor, its values, and for each row
/// where its instances end (or `None`: the row does not log it).
#[derive(Debug, Clone)]
struct Column {
    desc: ComponentDescriptor,
    values: Values,
    rows: Vec<Option<i32>>,
}

/// An entity's rows not sent yet, as columns.
#[derive(Debug, Clone, Default)]
pub(crate) struct Batch {
    row_ids: Vec<RowId>,
    times: Vec<i64>,
    columns: Vec<Column>,
}

/// Writes one row of a [`Batch`]: each call adds one component's instances
/// to the row (a second call for the same component adds to them).
#[derive(Debug)]
pub(crate) struct RowWriter<'a> {
    batch: &'a mut Batch,
    /// The next column to look at first (components come in the same
    /// order row after row).
    next: usize,
}

impl Batch {
    /// Whether it holds no row.
    pub fn is_empty(&self) -> bool {
        self.row_ids.is_empty()
    }

    /// Takes its rows, leaving it empty with room for as many (so that the
    /// next rows grow no vector).
    pub fn take(&mut self) -> Batch {
        let room = Batch {
            row_ids: Vec::with_capacity(self.row_ids.len()),
            times: Vec::with_capacity(self.times.len()),
            columns: self.columns.iter().map(Column::empty_like).collect(),
        };
        std::mem::replace(self, room)
    }

    /// Its rows.
    pub fn len(&self) -> usize {
        self.row_ids.len()
    }

    /// About how many bytes its values take.
    pub fn bytes(&self) -> usize {
        self.columns.iter().map(|c| c.values.bytes()).sum::<usize>() + self.len() * 24
    }

    /// Adds a row at `time` (its id made now) whose components `write`
    /// adds.
    pub fn row(&mut self, time: i64, write: impl FnOnce(&mut RowWriter<'_>)) {
        self.row_with_id(RowId::new(), time, write);
    }

    /// Adds row `id` at `time` whose components `write` adds (ids must
    /// increase, row after row, as [`RowId::new`] makes them).
    pub fn row_with_id(&mut self, id: RowId, time: i64, write: impl FnOnce(&mut RowWriter<'_>)) {
        self.row_ids.push(id);
        self.times.push(time);
        let mut w = RowWriter {
            batch: self,
            next: 0,
        };
        write(&mut w);
        // The components this row did not write: null in it.
        let n = self.row_ids.len();
        for c in &mut self.columns {
            if c.rows.len() < n {
                c.rows.push(None);
            }
        }
    }

    /// The chunk of `path` that holds the rows, on `timeline`; fails (with
    /// why) when Rerun's datatype for a component is not the one built
    /// here.
    pub fn into_chunk(self, path: &EntityPath, timeline: Timeline) -> Result<Chunk, String> {
        let mut components = Vec::with_capacity(self.columns.len());
        for c in self.columns {
            if c.rows.iter().all(Option::is_none) {
                // A component no row logs (kept from an earlier batch).
                continue;
            }
            let name = c.desc.component;
            let list = c.into_list().map_err(|e| format!("{name}: {e}"))?;
            components.push(list);
        }
        let time = TimeColumn::new(None, timeline, ScalarBuffer::from(self.times));
        let timelines = std::iter::once((*timeline.name(), time)).collect();
        Chunk::from_native_row_ids(
            ChunkId::new(),
            path.clone(),
            None,
            &self.row_ids,
            timelines,
            components.into_iter().collect(),
        )
        .map_err(|e| e.to_string())
    }
}

/// The tree nodes' label dictionary: `none` (outside every region), then
/// the formula's regions `props` (a node's letter is its index).
pub(crate) fn label_names(props: &[String]) -> Arc<StringArray> {
    let mut names = vec!["none"];
    names.extend(props.iter().map(String::as_str));
    Arc::new(StringArray::from(names))
}

/// The item field of a fixed-size list of 3 (Rerun's `Vec3D`).
fn vec3_field(dt: &DataType) -> Result<FieldRef, String> {
    match dt {
        DataType::FixedSizeList(f, 3) if f.data_type() == &DataType::Float32 => Ok(f.clone()),
        other => Err(format!(
            "expected a fixed-size list of 3 Float32, Rerun has {other}"
        )),
    }
}

/// Fails unless Rerun's datatype `dt` is `want`.
fn expect(dt: DataType, want: &DataType) -> Result<(), String> {
    if &dt == want {
        Ok(())
    } else {
        Err(format!("expected {want}, Rerun has {dt}"))
    }
}

impl Values {
    /// No values, with room for as many as these.
    fn empty_like(&self) -> Values {
        fn room<T>(v: &[T]) -> Vec<T> {
            Vec::with_capacity(v.len())
        }
        match self {
            Values::F64(v) => Values::F64(room(v)),
            Values::F32(v) => Values::F32(room(v)),
            Values::U32(v) => Values::U32(room(v)),
            Values::U16(v) => Values::U16(room(v)),
            Values::Bool(v) => Values::Bool(room(v)),
            Values::Vec3(v) => Values::Vec3(room(v)),
            Values::Utf8 { bytes, ends } => Values::Utf8 {
                bytes: room(bytes),
                ends: room(ends),
            },
            Values::Strips { xyz, ends } => Values::Strips {
                xyz: room(xyz),
                ends: room(ends),
            },
            Values::Nodes(n) => Values::Nodes(NodeValues {
                ids: room(&n.ids),
                parents: room(&n.parents),
                costs: room(&n.costs),
                letters: room(&n.letters),
                names: None,
            }),
        }
    }
}

impl Column {
    /// No rows, the same component, room for as many values and rows.
    fn empty_like(&self) -> Column {
        Column {
            desc: self.desc.clone(),
            values: self.values.empty_like(),
            rows: Vec::with_capacity(self.rows.len()),
        }
    }

    /// The column as the chunk holds it: a list per row.
    fn into_list(self) -> Result<(ComponentDescriptor, ListArray), String> {
        use rerun::components as c;
        let Column { desc, values, rows } = self;
        let array: ArrayRef = match values {
            Values::F64(v) => {
                expect(c::Scalar::arrow_datatype(), &DataType::Float64)?;
                Arc::new(Float64Array::from(v))
            }
            Values::F32(v) => {
                expect(c::Radius::arrow_datatype(), &DataType::Float32)?;
                Arc::new(Float32Array::from(v))
            }
            Values::U32(v) => {
                expect(c::Color::arrow_datatype(), &DataType::UInt32)?;
                Arc::new(UInt32Array::from(v))
            }
            Values::U16(v) => {
                expect(c::ClassId::arrow_datatype(), &DataType::UInt16)?;
                Arc::new(UInt16Array::from(v))
            }
            Values::Bool(v) => {
                expect(c::ShowLabels::arrow_datatype(), &DataType::Boolean)?;
                Arc::new(BooleanArray::from(v))
            }
            Values::Vec3(v) => {
                let field = vec3_field(&c::Position3D::arrow_datatype())?;
                Arc::new(FixedSizeListArray::new(
                    field,
                    3,
                    Arc::new(Float32Array::from(v)),
                    None,
                ))
            }
            Values::Utf8 { bytes, ends } => {
                expect(c::Text::arrow_datatype(), &DataType::Utf8)?;
                let offsets = offsets(&ends)?;
                let s =
                    StringArray::try_new(offsets, bytes.into(), None).map_err(|e| e.to_string())?;
                Arc::new(s)
            }
            Values::Strips { xyz, ends } => {
                let DataType::List(item) = c::LineStrip3D::arrow_datatype() else {
                    return Err("expected a list for line strips".to_string());
                };
                let point = vec3_field(item.data_type())?;
                let points =
                    FixedSizeListArray::new(point, 3, Arc::new(Float32Array::from(xyz)), None);
                Arc::new(ListArray::new(
                    item,
                    offsets(&ends)?,
                    Arc::new(points),
                    None,
                ))
            }
            Values::Nodes(n) => Arc::new(n.into_struct()?),
        };
        let ends: Vec<i32> = {
            let mut last = 0;
            rows.iter()
                .map(|e| {
                    if let Some(e) = e {
                        last = *e;
                    }
                    last
                })
                .collect()
        };
        let nulls = rows
            .iter()
            .any(Option::is_none)
            .then(|| NullBuffer::from_iter(rows.iter().map(Option::is_some)));
        let field = Arc::new(Field::new_list_field(array.data_type().clone(), true));
        let list =
            ListArray::try_new(field, offsets(&ends)?, array, nulls).map_err(|e| e.to_string())?;
        Ok((desc, list))
    }
}

/// The offsets of items ending at `ends` (from 0).
fn offsets(ends: &[i32]) -> Result<OffsetBuffer<i32>, String> {
    let mut all = Vec::with_capacity(ends.len() + 1);
    all.push(0);
    all.extend_from_slice(ends);
    if all.windows(2).any(|w| w[1] < w[0]) {
        return Err("offsets that go back".to_string());
    }
    Ok(OffsetBuffer::new(ScalarBuffer::from(all)))
}

impl NodeValues {
    /// The struct array (`id`, `parent` (null for a root), `cost`, `label`).
    fn into_struct(self) -> Result<StructArray, String> {
        let names = self
            .names
            .unwrap_or_else(|| Arc::new(StringArray::from(vec!["none"])));
        let fields = super::columns::node_fields();
        let parents: UInt32Array = self
            .parents
            .iter()
            .map(|&p| (p != super::columns::NONE).then_some(p))
            .collect();
        let labels = DictionaryArray::<UInt8Type>::try_new(UInt8Array::from(self.letters), names)
            .map_err(|e| format!("tree node labels: {e}"))?;
        let columns: Vec<ArrayRef> = vec![
            Arc::new(UInt32Array::from(self.ids)),
            Arc::new(parents),
            Arc::new(Float64Array::from(self.costs)),
            Arc::new(labels),
        ];
        StructArray::try_new(fields[..4].to_vec().into(), columns, None)
            .map_err(|e| format!("tree node columns: {e}"))
    }
}

/// No line strips yet (the kind of a strips column).
fn strips_kind() -> Values {
    Values::Strips {
        xyz: Vec::new(),
        ends: Vec::new(),
    }
}

/// One node of a tree cell's row (see [`RowWriter::tree_nodes`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct TreeRecord {
    /// Its id.
    pub id: u32,
    /// Its parent (`columns::NONE` for the root).
    pub parent: u32,
    /// Its cost.
    pub cost: f64,
    /// Where its edge starts (its parent's point; its own for the root).
    pub from: [f32; 2],
    /// Its point.
    pub to: [f32; 2],
    /// Its automaton state (the class id).
    pub state: u16,
    /// Its letter (index into the label names).
    pub letter: u8,
}

impl RowWriter<'_> {
    /// A tree cell's nodes, as `columns::Columns::nodes` logs them: each
    /// node's edge (a strip from `from` to `to` at height `z`) under
    /// `descs[0]`, its state as class id under `descs[1]`, its data under
    /// `descs[2]` (labels coded by `names`). Each column grown once per row
    /// and filled without a capacity check per value: a long run writes
    /// millions of these.
    pub fn tree_nodes(
        &mut self,
        descs: [&ComponentDescriptor; 3],
        names: &Arc<StringArray>,
        recs: &[TreeRecord],
        z: f32,
    ) {
        self.put(descs[0], strips_kind, |col| {
            if let Values::Strips { xyz, ends } = col {
                // Sized once, then filled: no capacity check per value.
                let start = xyz.len();
                xyz.resize(start + 6 * recs.len(), 0.0);
                for (o, r) in xyz[start..].chunks_exact_mut(6).zip(recs) {
                    o.copy_from_slice(&[r.from[0], r.from[1], z, r.to[0], r.to[1], z]);
                }
                let end = ends.last().copied().unwrap_or(0);
                ends.extend((1..=recs.len() as i32).map(|i| end + 2 * i));
            }
        });
        self.put(
            descs[1],
            || Values::U16(Vec::new()),
            |col| {
                if let Values::U16(v) = col {
                    v.extend(recs.iter().map(|r| r.state));
                }
            },
        );
        self.put(
            descs[2],
            || Values::Nodes(NodeValues::default()),
            |col| {
                if let Values::Nodes(v) = col {
                    if v.names.is_none() {
                        v.names = Some(Arc::clone(names));
                    }
                    v.ids.extend(recs.iter().map(|r| r.id));
                    v.parents.extend(recs.iter().map(|r| r.parent));
                    v.costs.extend(recs.iter().map(|r| r.cost));
                    v.letters.extend(recs.iter().map(|r| r.letter));
                }
            },
        );
    }

    /// The column of `desc` (made, with every earlier row null, if the
    /// batch has none yet), and that it is of `kind`'s variant.
    fn column(&mut self, desc: &ComponentDescriptor, kind: fn() -> Values) -> &mut Column {
        let cols = &mut self.batch.columns;
        let n = self.batch.row_ids.len();
        let i = if cols.get(self.next).is_some_and(|c| &c.desc == desc) {
            self.next
        } else if let Some(i) = cols.iter().position(|c| &c.desc == desc) {
            i
        } else {
            cols.push(Column {
                desc: desc.clone(),
                values: kind(),
                rows: vec![None; n - 1],
            });
            cols.len() - 1
        };
        self.next = i + 1;
        let c = &mut cols[i];
        if std::mem::discriminant(&c.values) != std::mem::discriminant(&kind()) {
            // One component, two kinds: a bug here; the new values win.
            c.values = kind();
            c.rows = vec![None; n - 1];
        }
        c
    }

    /// Adds to the current row's instances of `desc` (a column of `kind`):
    /// `fill` appends them to the column's values.
    fn put(
        &mut self,
        desc: &ComponentDescriptor,
        kind: fn() -> Values,
        fill: impl FnOnce(&mut Values),
    ) {
        let n = self.batch.row_ids.len();
        let c = self.column(desc, kind);
        fill(&mut c.values);
        Self::end(c, n);
    }

    /// Ends the current row's part of column `c` (row `n - 1`; a component
    /// written twice in one row gets both calls' instances).
    fn end(c: &mut Column, n: usize) {
        let end = Some(c.values.len() as i32);
        match c.rows.len().cmp(&n) {
            std::cmp::Ordering::Less => c.rows.push(end),
            _ => {
                if let Some(last) = c.rows.last_mut() {
                    *last = end;
                }
            }
        }
    }

    /// `Float64` instances.
    pub fn f64s(&mut self, desc: &ComponentDescriptor, values: impl IntoIterator<Item = f64>) {
        self.put(
            desc,
            || Values::F64(Vec::new()),
            |col| {
                if let Values::F64(v) = col {
                    v.extend(values);
                }
            },
        );
    }

    /// `Float32` instances (radii as Rerun stores them: negative for UI
    /// points).
    pub fn f32s(&mut self, desc: &ComponentDescriptor, values: impl IntoIterator<Item = f32>) {
        self.put(
            desc,
            || Values::F32(Vec::new()),
            |col| {
                if let Values::F32(v) = col {
                    v.extend(values);
                }
            },
        );
    }

    /// Colours (RGBA).
    pub fn colors(
        &mut self,
        desc: &ComponentDescriptor,
        values: impl IntoIterator<Item = [u8; 4]>,
    ) {
        self.put(
            desc,
            || Values::U32(Vec::new()),
            |col| {
                if let Values::U32(v) = col {
                    v.extend(values.into_iter().map(u32::from_be_bytes));
                }
            },
        );
    }

    /// One boolean.
    pub fn bool(&mut self, desc: &ComponentDescriptor, value: bool) {
        self.put(
            desc,
            || Values::Bool(Vec::new()),
            |col| {
                if let Values::Bool(v) = col {
                    v.push(value);
                }
            },
        );
    }

    /// Points (x, y, z).
    pub fn vec3s(
        &mut self,
        desc: &ComponentDescriptor,
        values: impl IntoIterator<Item = [f32; 3]>,
    ) {
        self.put(
            desc,
            || Values::Vec3(Vec::new()),
            |col| {
                if let Values::Vec3(v) = col {
                    for p in values {
                        v.extend_from_slice(&p);
                    }
                }
            },
        );
    }

    /// Strings.
    pub fn texts<'s>(
        &mut self,
        desc: &ComponentDescriptor,
        values: impl IntoIterator<Item = &'s str>,
    ) {
        let kind = || Values::Utf8 {
            bytes: Vec::new(),
            ends: Vec::new(),
        };
        self.put(desc, kind, |col| {
            if let Values::Utf8 { bytes, ends } = col {
                for s in values {
                    bytes.extend_from_slice(s.as_bytes());
                    ends.push(bytes.len() as i32);
                }
            }
        });
    }

    /// Line strips: `points`, cut into strips of `lens` points each.
    pub fn strips(
        &mut self,
        desc: &ComponentDescriptor,
        points: impl IntoIterator<Item = [f32; 3]>,
        lens: impl IntoIterator<Item = usize>,
    ) {
        self.put(desc, strips_kind, |col| {
            if let Values::Strips { xyz, ends } = col {
                for p in points {
                    xyz.extend_from_slice(&p);
                }
                let mut end = ends.last().copied().unwrap_or(0);
                for n in lens {
                    end += n as i32;
                    ends.push(end);
                }
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rerun::AsComponents as _;
    use rerun::time::TimePoint;

    /// The rows' values of each component of `chunk`, as text (`None`: the
    /// row does not log it).
    fn rows(chunk: &Chunk) -> Vec<(String, Vec<Option<String>>)> {
        let mut out: Vec<(String, Vec<Option<String>>)> = chunk
            .components()
            .iter()
            .map(|(name, col)| {
                let list = &col.list_array;
                let rows = (0..list.len())
                    .map(|i| (!list.is_null(i)).then(|| format!("{:?}", list.value(i))))
                    .collect();
                (name.to_string(), rows)
            })
            .collect();
        out.sort();
        out
    }

    /// Both ways of logging rows give the same chunk: Rerun's archetypes
    /// row by row (the chunk builder), and the columns of a `Batch`;
    /// including a row that leaves a component out and a splat.
    #[test]
    fn columns_hold_what_the_archetypes_would_log() {
        let timeline = Timeline::new_sequence("iteration");
        let path = EntityPath::from("a/b");
        let radius = |r: f32| rerun::Radius::new_ui_points(r);
        let rows_in = [
            (
                vec![[0.0f32, 1.0, 2.0], [3.0, 4.0, 5.0]],
                vec![[255u8, 0, 0, 255], [0, 9, 0, 128]],
                vec!["x_rand", ""],
                vec![2.0f32, 3.0],
                true,
            ),
            (
                vec![[7.0, 7.0, 7.0]],
                vec![[1, 2, 3, 4]],
                vec!["q"],
                vec![5.0],
                false,
            ),
            (vec![], vec![], vec![], vec![], true),
        ];
        let mut builder = Chunk::builder(path.clone());
        let mut batch = Batch::default();
        for (t, (pos, colors, labels, radii, with_radii)) in rows_in.iter().enumerate() {
            let mut points = rerun::Points3D::new(pos.iter().copied())
                .with_colors(colors.iter().copied())
                .with_labels(labels.iter().copied())
                .with_show_labels(true);
            if *with_radii {
                points = points.with_radii(radii.iter().map(|&r| radius(r)));
            }
            let id = RowId::new();
            builder = builder.with_serialized_batches(
                id,
                TimePoint::default().with(timeline, t as i64),
                points.as_serialized_batches(),
            );
            batch.row_with_id(id, t as i64, |r| {
                r.vec3s(
                    &rerun::Points3D::descriptor_positions(),
                    pos.iter().copied(),
                );
                r.colors(
                    &rerun::Points3D::descriptor_colors(),
                    colors.iter().copied(),
                );
                r.texts(
                    &rerun::Points3D::descriptor_labels(),
                    labels.iter().copied(),
                );
                r.bool(&rerun::Points3D::descriptor_show_labels(), true);
                if *with_radii {
                    r.f32s(
                        &rerun::Points3D::descriptor_radii(),
                        radii.iter().map(|&r| radius(r).0.0),
                    );
                }
            });
        }
        let want = builder.build().unwrap();
        let got = batch.into_chunk(&path, timeline).unwrap();
        assert_eq!(rows(&got), rows(&want));
        assert_eq!(got.row_ids_slice(), want.row_ids_slice());
        let times = |c: &Chunk| c.timelines()[timeline.name()].times_raw().to_vec();
        assert_eq!(times(&got), times(&want));
    }

    #[test]
    fn strips_texts_and_scalars_as_the_archetypes() {
        let timeline = Timeline::new_sequence("iteration");
        let path = EntityPath::from("s");
        let mut builder = Chunk::builder(path.clone());
        let mut batch = Batch::default();
        let strips: [&[[f32; 3]]; 2] = [&[[0.0, 0.0, 1.0], [1.0, 1.0, 1.0]], &[[2.0, 2.0, 2.0]]];
        for t in 0..3i64 {
            let mut batches = rerun::LineStrips3D::new(strips.iter().map(|s| s.to_vec()))
                .with_labels(["a", "b"])
                .as_serialized_batches();
            batches.extend(
                rerun::TextLog::new(format!("line {t}"))
                    .with_level("INFO")
                    .as_serialized_batches(),
            );
            batches.extend(rerun::Scalars::single(t as f64 * 0.5).as_serialized_batches());
            let id = RowId::new();
            builder = builder.with_serialized_batches(
                id,
                TimePoint::default().with(timeline, t),
                batches,
            );
            let text = format!("line {t}");
            batch.row_with_id(id, t, |r| {
                r.strips(
                    &rerun::LineStrips3D::descriptor_strips(),
                    strips.iter().flat_map(|s| s.iter().copied()),
                    strips.iter().map(|s| s.len()),
                );
                r.texts(&rerun::LineStrips3D::descriptor_labels(), ["a", "b"]);
                r.texts(&rerun::TextLog::descriptor_text(), [text.as_str()]);
                r.texts(&rerun::TextLog::descriptor_level(), ["INFO"]);
                r.f64s(&rerun::Scalars::descriptor_scalars(), [t as f64 * 0.5]);
            });
        }
        let want = builder.build().unwrap();
        let got = batch.into_chunk(&path, timeline).unwrap();
        assert_eq!(rows(&got), rows(&want));
    }

    /// A component that first appears in a later row is null in the rows
    /// before it; one written twice in a row holds both calls' values.
    #[test]
    fn late_and_repeated_components() {
        let d = rerun::Scalars::descriptor_scalars();
        let e = rerun::TextLog::descriptor_text();
        let mut batch = Batch::default();
        batch.row(0, |r| r.f64s(&d, [1.0]));
        batch.row(1, |r| {
            r.texts(&e, ["x"]);
            r.f64s(&d, [2.0]);
            r.f64s(&d, [3.0]);
        });
        batch.row(2, |_| {});
        let chunk = batch
            .into_chunk(&EntityPath::from("c"), Timeline::new_sequence("iteration"))
            .unwrap();
        let rows = rows(&chunk);
        let text: Vec<_> = rows
            .iter()
            .find(|(n, _)| n.contains("text"))
            .unwrap()
            .1
            .clone();
        assert_eq!(text[0], None);
        assert!(text[1].as_deref().is_some_and(|s| s.contains("\"x\"")));
        assert_eq!(text[2], None);
        let scalars = &rows.iter().find(|(n, _)| n.contains("scalars")).unwrap().1;
        assert!(scalars[0].as_deref().is_some_and(|s| s.contains("1.0")));
        let second = scalars[1].as_deref().unwrap();
        assert!(second.contains("2.0") && second.contains("3.0"), "{second}");
        assert_eq!(scalars[2], None);
    }
}
