//! [`Writer`]: where a recorder's data goes, and what becomes of a logging
//! error (kept as the recording's first error, never a panic).
//!
//! The rows a recorder logs at the iterations (the overlay, the text, the
//! series) are written as columns ([`Writer::row`], [`super::batch`]: a
//! row is a few vector pushes, no archetype serialization) or, for the rare
//! ones, logged as components ([`Writer::log`]); both are gathered per
//! entity and sent as one chunk of many rows
//! ([`MAX_ROWS`] or [`MAX_BYTES`], or at [`Writer::flush`]: the checkpoints,
//! the end of the run), not one at a time through Rerun's batcher: a row
//! then costs no channel send and no wake-up of the batching thread, and
//! what a recorder holds is bounded by those limits. The chunks are built
//! (the rows' arrays concatenated) and handed to the stream by a thread of
//! the writer's own, beside the planner; at most [`QUEUED`] batches of rows
//! wait for it.

use std::cell::{Cell, RefCell};
use std::collections::HashMap;
use std::sync::Arc;

use rerun::external::arrow::array::Array as _;
use rerun::log::{Chunk, RowId};
use rerun::time::{TimePoint, Timeline};
use rerun::{AsComponents, EntityPath, RecordingStream, SerializedComponentBatch};

use super::batch::{Batch, RowWriter};
use super::{Shared, TIMELINE};

/// The most rows of one entity a writer holds before it sends them.
pub(crate) const MAX_ROWS: usize = 512;

/// The most bytes (of Arrow buffers) of one entity's rows a writer holds
/// before it sends them.
pub(crate) const MAX_BYTES: usize = 1024 * 1024;

/// A row: its id, its iteration, its components.
pub(crate) type Row = (RowId, i64, Vec<SerializedComponentBatch>);

/// One entity's rows not sent yet: those logged as components, and those
/// written as columns ([`Writer::row`]).
#[derive(Debug, Default)]
struct Pending {
    rows: Vec<Row>,
    bytes: usize,
    batch: Batch,
}

/// The batches of rows that may wait for the writer's thread.
pub(crate) const QUEUED: usize = 8;

/// What the writer's thread does.
enum Job {
    /// Make these rows of this entity a chunk and send it.
    Rows(EntityPath, Vec<Row>),
    /// Make these columns of this entity a chunk and send it.
    Batch(EntityPath, Batch),
    /// Say when every job before is done.
    Done(std::sync::mpsc::SyncSender<()>),
}

/// The writer's thread: builds chunks of rows and sends them to `rec`;
/// reports what fails into `shared`.
fn chunk_thread(rec: RecordingStream, shared: Arc<Shared>, jobs: std::sync::mpsc::Receiver<Job>) {
    let timeline = Timeline::new_sequence(TIMELINE);
    for job in jobs {
        match job {
            Job::Rows(path, rows) => send_chunk(&rec, &shared, timeline, &path, rows),
            Job::Batch(path, batch) => send_batch(&rec, &shared, timeline, &path, batch),
            Job::Done(done) => {
                let _ = done.send(());
            }
        }
    }
}

/// Builds one chunk of `path` from `rows` and sends it to `rec`; a chunk that
/// cannot be built is reported into `shared`.
fn send_chunk(
    rec: &RecordingStream,
    shared: &Shared,
    timeline: Timeline,
    path: &EntityPath,
    rows: Vec<Row>,
) {
    let mut chunk = Chunk::builder(path.clone());
    for (row, time, batches) in rows {
        chunk =
            chunk.with_serialized_batches(row, TimePoint::default().with(timeline, time), batches);
    }
    match chunk.build() {
        Ok(chunk) => rec.send_chunk(chunk),
        Err(e) => shared.report(format!("{path}: {e}")),
    }
}

/// Builds one chunk of `path` from the columns of `batch` and sends it to
/// `rec`; a chunk that cannot be built is reported into `shared`.
fn send_batch(
    rec: &RecordingStream,
    shared: &Shared,
    timeline: Timeline,
    path: &EntityPath,
    batch: Batch,
) {
    match batch.into_chunk(path, timeline) {
        Ok(chunk) => rec.send_chunk(chunk),
        Err(e) => shared.report(format!("{path}: {e}")),
    }
}

/// A recorder's stream and the recording's shared state: every part of the
/// recorder logs through it.
#[derive(Debug)]
pub(crate) struct Writer {
    /// The stream.
    pub rec: RecordingStream,
    /// The recording's state shared by its recorders (the first error).
    pub shared: Arc<Shared>,
    /// The current iteration (the time of the rows logged now).
    time: Cell<i64>,
    pending: RefCell<HashMap<EntityPath, Pending>>,
    /// The writer's thread and its queue (none if it could not start: the
    /// chunks are then built here).
    jobs: Option<std::sync::mpsc::SyncSender<Job>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl std::fmt::Debug for Job {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Job::Rows(path, rows) => write!(f, "Rows({path}, {} rows)", rows.len()),
            Job::Batch(path, batch) => write!(f, "Batch({path}, {} rows)", batch.len()),
            Job::Done(_) => write!(f, "Done"),
        }
    }
}

impl Drop for Writer {
    fn drop(&mut self) {
        self.flush();
        self.jobs = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Writer {
    /// A writer into `rec`.
    pub fn new(rec: RecordingStream, shared: Arc<Shared>) -> Writer {
        let (tx, rx) = std::sync::mpsc::sync_channel(QUEUED);
        let (r, sh) = (rec.clone(), Arc::clone(&shared));
        let thread = std::thread::Builder::new()
            .name("nngtl recorder".into())
            .spawn(move || chunk_thread(r, sh, rx))
            .ok();
        Writer {
            rec,
            shared,
            time: Cell::new(0),
            pending: RefCell::default(),
            jobs: thread.is_some().then_some(tx),
            thread,
        }
    }

    /// Sends `rows` of `path` as one chunk (built on the writer's thread).
    pub fn send_rows(&self, path: &EntityPath, rows: Vec<Row>) {
        if !rows.is_empty() {
            self.run(Job::Rows(path.clone(), rows));
        }
    }

    /// Sends the rows of `batch` of `path` as one chunk (built on the
    /// writer's thread).
    pub fn send_batch(&self, path: &EntityPath, batch: Batch) {
        if !batch.is_empty() {
            self.run(Job::Batch(path.clone(), batch));
        }
    }

    /// Hands `job` to the writer's thread (or does it here if there is none).
    fn run(&self, job: Job) {
        let job = match &self.jobs {
            Some(tx) => match tx.send(job) {
                Ok(()) => return,
                Err(std::sync::mpsc::SendError(job)) => job,
            },
            None => job,
        };
        let timeline = Timeline::new_sequence(TIMELINE);
        match job {
            Job::Rows(path, rows) => send_chunk(&self.rec, &self.shared, timeline, &path, rows),
            Job::Batch(path, batch) => {
                send_batch(&self.rec, &self.shared, timeline, &path, batch);
            }
            Job::Done(_) => {}
        }
    }

    /// Writes a row of `path` at the current time as columns: `write` adds
    /// its components (see [`Batch`]). Cheaper than [`Writer::log`] by far;
    /// for the rows logged at every iteration.
    pub fn row(&self, path: &EntityPath, write: impl FnOnce(&mut RowWriter<'_>)) {
        let full = {
            let mut pending = self.pending.borrow_mut();
            let p = pending.entry(path.clone()).or_default();
            p.batch.row(self.time.get(), write);
            p.batch.len() >= MAX_ROWS || p.batch.bytes() >= MAX_BYTES
        };
        if full {
            self.send(path);
        }
    }

    /// Moves the time of what is logged from now on to `iteration`.
    pub fn set_time(&self, iteration: u64) {
        self.time.set(iteration as i64);
        self.rec.set_time_sequence(TIMELINE, iteration as i64);
    }

    /// Keeps `e` as the recording's first error, if it is the first.
    pub fn report(&self, e: impl std::fmt::Display) {
        self.shared.report(e);
    }

    /// Reports the error of a logging call, if any.
    pub fn ok<T>(&self, r: Result<T, rerun::RecordingStreamError>) {
        if let Err(e) = r {
            self.report(e);
        }
    }

    /// Logs `what` to `path` at the current time.
    pub fn log(&self, path: &EntityPath, what: &impl AsComponents) {
        self.log_batches(path, what.as_serialized_batches());
    }

    /// Logs `what` to `path` as static data (sent at once).
    pub fn log_static(&self, path: &EntityPath, what: &impl AsComponents) {
        let r = self.rec.log_static(path.clone(), what);
        self.ok(r);
    }

    /// Logs serialized component batches to `path` at the current time.
    pub fn log_batches(
        &self,
        path: &EntityPath,
        batches: impl IntoIterator<Item = SerializedComponentBatch>,
    ) {
        let batches: Vec<SerializedComponentBatch> = batches.into_iter().collect();
        let bytes: usize = batches
            .iter()
            .map(|b| b.array.get_buffer_memory_size())
            .sum();
        let full = {
            let mut pending = self.pending.borrow_mut();
            let p = pending.entry(path.clone()).or_default();
            p.rows.push((RowId::new(), self.time.get(), batches));
            p.bytes += bytes;
            p.rows.len() >= MAX_ROWS || p.bytes >= MAX_BYTES
        };
        if full {
            self.send(path);
        }
    }

    /// Logs one scalar to `path` at the current time (as
    /// `rerun::Scalars::single` does).
    pub fn scalar(&self, path: &EntityPath, value: f64) {
        let desc = rerun::Scalars::descriptor_scalars();
        self.row(path, |r| r.f64s(&desc, [value]));
    }

    /// Sends the rows of `path` not sent yet.
    fn send(&self, path: &EntityPath) {
        let (rows, batch) = self
            .pending
            .borrow_mut()
            .get_mut(path)
            .map(|p| {
                p.bytes = 0;
                (std::mem::take(&mut p.rows), p.batch.take())
            })
            .unwrap_or_default();
        self.send_rows(path, rows);
        self.send_batch(path, batch);
    }

    /// Sends every row not sent yet, and waits until the writer's thread
    /// handed them to the stream.
    pub fn flush(&self) {
        self.send_pending();
        if let Some(tx) = &self.jobs {
            let (done, wait) = std::sync::mpsc::sync_channel(1);
            if tx.send(Job::Done(done)).is_ok() {
                let _ = wait.recv();
            }
        }
    }

    /// Sends every row not sent yet (to the writer's thread).
    fn send_pending(&self) {
        let paths: Vec<EntityPath> = self
            .pending
            .borrow()
            .iter()
            .filter(|(_, p)| !p.rows.is_empty() || !p.batch.is_empty())
            .map(|(k, _)| k.clone())
            .collect();
        for path in paths {
            self.send(&path);
        }
    }
}
