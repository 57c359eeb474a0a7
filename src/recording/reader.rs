//! Reading a recording back through Rerun's own decoder and store: the
//! entities, their archetypes and components, the timeline, and the tree of a
//! run as the viewer shows it at any iteration (latest-at queries, clears
//! included). Used by the tests, and by whoever renders a recording.

use std::collections::{BTreeMap, BTreeSet};
use std::io::BufReader;
use std::path::Path;

use rerun::external::arrow::array::{
    Array, ArrayRef, DictionaryArray, FixedSizeListArray, Float32Array, Float64Array, ListArray,
    StringArray, StructArray, UInt16Array, UInt32Array,
};
use rerun::external::arrow::datatypes::{ArrowDictionaryKeyType, UInt8Type, UInt16Type};
use rerun::external::re_chunk_store::LatestAtQuery;
use rerun::external::re_entity_db::EntityDb;
use rerun::log::LogMsg;
use rerun::{ComponentIdentifier, EntityPath, StoreKind, TimelineName};

use super::paths::Entities;
use super::{RecordingError, TIMELINE};

/// One thing a spatial view draws: an entity and a kind (`points`, `lines`,
/// `mesh`; `2D points`, `2D lines`, `image`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Drawn {
    /// The entity's path.
    pub entity: String,
    /// What it draws.
    pub kind: &'static str,
    /// Whether the viewer gives it a depth offset (2D kinds: on WebGL, the
    /// offsets shift drawings, the more the more such entities a view has).
    pub depth_offset: bool,
}

/// A tree node as a recording holds it.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedNode {
    /// Its id in its tree.
    pub id: u32,
    /// Its position (as logged: `f32`).
    pub point: [f32; 2],
    /// Its automaton state.
    pub state: u32,
    /// Its parent; `None` for the root.
    pub parent: Option<u32>,
    /// Its cost from the root.
    pub cost: f64,
    /// Its region label as the log names it (`none` outside every region of
    /// the formula).
    pub label: String,
    /// The edge from its parent, as drawn (`[parent point, point]`).
    pub edge: [[f32; 2]; 2],
}

/// A decoded recording: Rerun's [`EntityDb`] of the recording store, plus what
/// the decoder saw.
pub struct RecordingReader {
    db: EntityDb,
    /// Blueprint stores found in the file.
    pub blueprints: usize,
    /// Messages decoded.
    pub messages: usize,
    /// Whether decoding stopped at a cut-short message (an interrupted run).
    pub truncated: bool,
}

impl std::fmt::Debug for RecordingReader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RecordingReader")
            .field("messages", &self.messages)
            .field("blueprints", &self.blueprints)
            .field("truncated", &self.truncated)
            .finish_non_exhaustive()
    }
}

fn as_entity(path: &str) -> EntityPath {
    EntityPath::from(path)
}

impl RecordingReader {
    /// Decodes the file at `path` with `re_log_encoding` and loads its
    /// recording store into an `EntityDb`.
    pub fn open(path: impl AsRef<Path>) -> Result<RecordingReader, RecordingError> {
        let path = path.as_ref();
        let file = std::fs::File::open(path).map_err(|source| RecordingError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let decoder =
            rerun::external::re_log_encoding::DecoderApp::decode_lazy(BufReader::new(file));
        let mut db: Option<EntityDb> = None;
        let mut blueprints = BTreeSet::new();
        let (mut messages, mut truncated) = (0, false);
        let decode_err = |message: String| RecordingError::Decode {
            path: path.to_path_buf(),
            message,
        };
        for msg in decoder {
            let msg = match msg {
                Ok(m) => m,
                Err(_) if messages > 0 => {
                    truncated = true;
                    break;
                }
                Err(e) => return Err(decode_err(e.to_string())),
            };
            messages += 1;
            let store = msg.store_id().clone();
            if store.kind() != StoreKind::Recording {
                blueprints.insert(store);
                continue;
            }
            let db = db.get_or_insert_with(|| EntityDb::new(store.clone()));
            if db.store_id() != &store {
                return Err(decode_err("more than one recording in the file".into()));
            }
            db.add_log_msg(&msg)
                .map_err(|e| decode_err(e.to_string()))?;
            let _: &LogMsg = &msg;
        }
        let db = db.ok_or_else(|| decode_err("no recording in the file".into()))?;
        Ok(RecordingReader {
            db,
            blueprints: blueprints.len(),
            messages,
            truncated,
        })
    }

    /// The underlying Rerun store.
    pub fn db(&self) -> &EntityDb {
        &self.db
    }

    /// Every entity with data, sorted, without the leading `/`.
    pub fn entity_paths(&self) -> Vec<String> {
        let engine = self.db.storage_engine();
        engine
            .store()
            .all_entities_sorted()
            .into_iter()
            .map(|e| e.to_string().trim_start_matches('/').to_string())
            .collect()
    }

    /// The components of an entity (their identifiers, e.g. `Points2D:positions`).
    pub fn components(&self, entity: &str) -> BTreeSet<String> {
        let engine = self.db.storage_engine();
        engine
            .store()
            .schema()
            .all_components_for_entity(&as_entity(entity))
            .map(|set| set.iter().map(|c| c.to_string()).collect())
            .unwrap_or_default()
    }

    /// The components of an entity whose latest row holds one value per
    /// instance (more than one value), not one for all: the viewer's hover
    /// card shows an instance's data only when there are at most 3 of them.
    pub fn per_instance_components(&self, entity: &str) -> BTreeSet<String> {
        self.components(entity)
            .into_iter()
            .filter(|c| {
                self.latest(entity, c, Some(i64::MAX))
                    .or_else(|| self.latest(entity, c, None))
                    .is_some_and(|a| a.len() > 1)
            })
            .collect()
    }

    /// The archetypes logged to an entity (short names, e.g. `Points2D`).
    pub fn archetypes(&self, entity: &str) -> BTreeSet<String> {
        let engine = self.db.storage_engine();
        let store = engine.store();
        let path = as_entity(entity);
        let Some(set) = store.schema().all_components_for_entity(&path) else {
            return BTreeSet::new();
        };
        set.iter()
            .filter_map(|&c| store.schema().entity_component_descriptor(&path, c))
            .filter_map(|d| d.archetype.map(|a| a.short_name().to_string()))
            .collect()
    }

    /// The timelines, by name.
    pub fn timelines(&self) -> Vec<String> {
        self.db.timelines().keys().map(|t| t.to_string()).collect()
    }

    /// The last iteration with data on the `iteration` timeline.
    pub fn last_iteration(&self) -> Option<i64> {
        self.db
            .time_range_for(&TimelineName::from(TIMELINE))
            .map(|r| r.max().as_i64())
    }

    /// The latest value of `component` on `entity` at iteration `at` (`None`:
    /// static data only), as the viewer would show it.
    pub fn latest(&self, entity: &str, component: &str, at: Option<i64>) -> Option<ArrayRef> {
        let query = match at {
            Some(t) => LatestAtQuery::new(TimelineName::from(TIMELINE), t),
            None => LatestAtQuery::new_static(),
        };
        let component = ComponentIdentifier::try_new(component).ok()?;
        self.db
            .latest_at(&query, &as_entity(entity), [component])
            .component_batch_raw(component)
    }

    /// What a spatial view with `roots` (path prefixes, e.g. `world/`) draws,
    /// as the viewer counts it: one (entity, visualizer) pair per entity and
    /// kind of thing it ever draws, cleared or not.
    pub fn view_entities(&self, roots: &[&str]) -> Vec<Drawn> {
        // The viewer gives every pair of a 2D kind its own depth offset
        // (which shifts drawings on WebGL); 3D kinds get none.
        const DRAWN: [(&str, &str, bool); 6] = [
            ("Points2D:positions", "2D points", true),
            ("LineStrips2D:strips", "2D lines", true),
            ("Image:buffer", "image", true),
            ("Points3D:positions", "points", false),
            ("LineStrips3D:strips", "lines", false),
            ("Mesh3D:vertex_positions", "mesh", false),
        ];
        let mut out = Vec::new();
        for e in self.entity_paths() {
            if !roots.iter().any(|r| e.starts_with(r)) {
                continue;
            }
            let components = self.components(&e);
            for (c, kind, depth_offset) in DRAWN {
                if components.contains(c) {
                    out.push(Drawn {
                        entity: e.clone(),
                        kind,
                        depth_offset,
                    });
                }
            }
        }
        out
    }

    /// The latest string of a component (first instance).
    pub fn latest_string(&self, entity: &str, component: &str, at: Option<i64>) -> Option<String> {
        let a = self.latest(entity, component, at)?;
        let s = a.as_any().downcast_ref::<StringArray>()?;
        (!s.is_empty()).then(|| s.value(0).to_string())
    }

    /// The number of instances of a component at `at`.
    pub fn latest_len(&self, entity: &str, component: &str, at: Option<i64>) -> usize {
        self.latest(entity, component, at).map_or(0, |a| a.len())
    }

    /// The last checkpoint of a strategy's run: the iteration up to which the
    /// file is known to hold everything (see [`super::RecordedRun::checkpoint`]).
    pub fn checkpoint(&self, strategy: &str) -> Option<i64> {
        let a = self.latest(
            &Entities::of(strategy).checkpoint,
            "iteration",
            Some(i64::MAX),
        )?;
        let a = a
            .as_any()
            .downcast_ref::<rerun::external::arrow::array::UInt64Array>()?;
        (!a.is_empty()).then(|| a.value(0) as i64)
    }

    /// The tree phases a strategy recorded (`prefix`, `suffix_0`, ...).
    pub fn phases(&self, strategy: &str) -> Vec<String> {
        let out: BTreeSet<String> = self
            .texts(&Entities::of(strategy).tree, "phase")
            .into_iter()
            .map(|(_, p)| p)
            .collect();
        out.into_iter().collect()
    }

    /// The tree of `strategy`'s `phase` as the recording shows it at iteration
    /// `at`: while it grows, the union of the latest-at contents of the
    /// growing tree's bucket entities (`<S>/world/tree/...`, whose `phase`
    /// says which tree they show); once it finished, its nodes in the
    /// finished trees' entities (`<S>/world/finished/tree` and below it). By id. Fails if two
    /// entities show the same node or a column is malformed.
    pub fn tree_at(
        &self,
        strategy: &str,
        phase: &str,
        at: i64,
    ) -> Result<Vec<RecordedNode>, String> {
        let paths = Entities::of(strategy);
        let growing = self
            .latest_string(&paths.tree, "phase", Some(at))
            .as_deref()
            == Some(phase);
        let mut nodes: BTreeMap<u32, RecordedNode> = BTreeMap::new();
        for e in self.entity_paths() {
            let bucket = growing && paths.is_tree_node_entity(&e);
            if !bucket && !paths.is_finished_tree_entity(&e) {
                continue;
            }
            let get = |c: &str| self.latest(&e, c, Some(at));
            let Some(node) = get("node") else {
                continue;
            };
            let node = down::<StructArray>(&node, &e, "node")?;
            let field = |name: &str| {
                node.column_by_name(name)
                    .ok_or(format!("{e}: node has no field {name}"))
            };
            let ids = down::<UInt32Array>(field("id")?, &e, "node id")?;
            let n = ids.len();
            let states = get("LineStrips3D:class_ids").ok_or(format!("{e}: no class ids"))?;
            let states = down::<UInt16Array>(&states, &e, "class ids")?;
            let parents = down::<UInt32Array>(field("parent")?, &e, "node parent")?;
            let costs = down::<Float64Array>(field("cost")?, &e, "node cost")?;
            let labels = dictionary::<UInt8Type>(field("label")?, &e, "node label")?;
            let strips = get("LineStrips3D:strips").ok_or(format!("{e}: no strips"))?;
            let strips = strips
                .as_any()
                .downcast_ref::<ListArray>()
                .ok_or(format!("{e}: strips are not a list"))?;
            let mut edges = Vec::with_capacity(strips.len());
            for i in 0..strips.len() {
                let s = points_of(&strips.value(i), &e)?;
                if s.len() != 2 {
                    return Err(format!("{e}: edge {i} has {} points", s.len()));
                }
                edges.push([s[0], s[1]]);
            }
            // The finished trees' entity holds every finished tree, by phase.
            let phases = match bucket {
                true => None,
                false => Some(dictionary::<UInt16Type>(field("phase")?, &e, "node phase")?),
            };
            if states.len() != n || edges.len() != n {
                return Err(format!(
                    "{e}: {n} nodes but {} states and {} edges",
                    states.len(),
                    edges.len()
                ));
            }
            for (i, &edge) in edges.iter().enumerate() {
                if phases.as_ref().is_some_and(|p| p[i] != phase) {
                    continue;
                }
                let id = ids.value(i);
                let node = RecordedNode {
                    id,
                    // A node is where its edge ends.
                    point: edge[1],
                    state: states.value(i) as u32,
                    parent: parents.is_valid(i).then(|| parents.value(i)),
                    cost: costs.value(i),
                    label: labels[i].to_string(),
                    edge,
                };
                if nodes.insert(id, node).is_some() {
                    return Err(format!(
                        "node #{id} shown by two entities at iteration {at} ({e})"
                    ));
                }
            }
        }
        Ok(nodes.into_values().collect())
    }

    /// Every line a strategy's text log holds, with its iteration, in order.
    pub fn log_lines(&self, strategy: &str) -> Vec<(i64, String)> {
        self.texts(&Entities::of(strategy).log, "TextLog:text")
    }

    /// Every per-iteration document (`<strategy>/why`, Markdown) with its
    /// iteration, in order.
    pub fn documents(&self, strategy: &str) -> Vec<(i64, String)> {
        self.texts(&Entities::of(strategy).why, "TextDocument:text")
    }

    /// The iterations of the rows of `entity` that hold `component`, in
    /// order (a time appears once per row logged at it).
    pub fn row_times(&self, entity: &str, component: &str) -> Vec<i64> {
        let path = as_entity(entity);
        let Ok(component) = ComponentIdentifier::try_new(component) else {
            return Vec::new();
        };
        let engine = self.db.storage_engine();
        let timeline = TimelineName::from(TIMELINE);
        let mut out: Vec<i64> = engine
            .store()
            .iter_physical_chunks()
            .filter(|c| c.entity_path() == &path)
            .flat_map(|c| {
                c.iter_component_indices(timeline, component)
                    .map(|(t, _)| t.as_i64())
                    .collect::<Vec<_>>()
            })
            .collect();
        out.sort_unstable();
        out
    }

    /// Every value of a text `component` of `entity`, with its iteration, in order.
    fn texts(&self, entity: &str, component: &'static str) -> Vec<(i64, String)> {
        let path = as_entity(entity);
        let engine = self.db.storage_engine();
        let store = engine.store();
        let mut out = Vec::new();
        let timeline = TimelineName::from(TIMELINE);
        let component = component.into();
        for chunk in store.iter_physical_chunks() {
            if chunk.entity_path() != &path {
                continue;
            }
            let Some(list) = chunk.components().get_array(component) else {
                continue;
            };
            let times: Vec<i64> = chunk
                .iter_component_indices(timeline, component)
                .map(|(t, _)| t.as_i64())
                .collect();
            for (row, t) in (0..list.len()).filter(|&r| list.is_valid(r)).zip(times) {
                let v = list.value(row);
                if let Some(s) = v.as_any().downcast_ref::<StringArray>()
                    && !s.is_empty()
                {
                    out.push((t, s.value(0).to_string()));
                }
            }
        }
        out.sort_by_key(|(t, _)| *t);
        out
    }
}

/// The values of a dictionary-coded string column, one per row.
fn dictionary<K: ArrowDictionaryKeyType>(
    a: &ArrayRef,
    entity: &str,
    what: &str,
) -> Result<Vec<String>, String> {
    let dict = down::<DictionaryArray<K>>(a, entity, what)?;
    let values = dict
        .downcast_dict::<StringArray>()
        .ok_or(format!("{entity}: {what} values are not strings"))?;
    Ok(values
        .into_iter()
        .map(|v| v.unwrap_or_default().to_string())
        .collect())
}

fn down<'a, T: 'static>(a: &'a ArrayRef, entity: &str, what: &str) -> Result<&'a T, String> {
    a.as_any().downcast_ref::<T>().ok_or(format!(
        "{entity}: {what} has an unexpected type {}",
        a.data_type()
    ))
}

/// The workspace points (x, y) of a (possibly sliced) array of 2D or 3D
/// vectors (a 3D one's z is its layer's height).
fn points_of(a: &ArrayRef, entity: &str) -> Result<Vec<[f32; 2]>, String> {
    let fsl = a
        .as_any()
        .downcast_ref::<FixedSizeListArray>()
        .ok_or(format!("{entity}: points are not fixed-size lists"))?;
    let mut out = Vec::with_capacity(fsl.len());
    for i in 0..fsl.len() {
        let v = fsl.value(i);
        let v = v
            .as_any()
            .downcast_ref::<Float32Array>()
            .ok_or(format!("{entity}: points are not f32"))?;
        if v.len() != 2 && v.len() != 3 {
            return Err(format!("{entity}: a point with {} coordinates", v.len()));
        }
        out.push([v.value(0), v.value(1)]);
    }
    Ok(out)
}
