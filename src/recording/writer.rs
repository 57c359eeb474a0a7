//! [`Writer`]: where a recorder's data goes, and what becomes of a logging
//! error (kept as the recording's first error, never a panic).

use std::sync::Arc;

use rerun::{AsComponents, EntityPath, RecordingStream, SerializedComponentBatch};

use super::Shared;

/// A recorder's stream and the recording's shared state: every part of the
/// recorder logs through it.
#[derive(Debug)]
pub(crate) struct Writer {
    /// The stream.
    pub rec: RecordingStream,
    /// The recording's state shared by its recorders (the first error).
    pub shared: Arc<Shared>,
}

impl Writer {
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
        let r = self.rec.log(path.clone(), what);
        self.ok(r);
    }

    /// Logs `what` to `path` as static data.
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
        let r = self
            .rec
            .log_serialized_batches(path.clone(), false, batches);
        self.ok(r);
    }

    /// Logs one scalar to `path` at the current time.
    pub fn scalar(&self, path: &EntityPath, value: f64) {
        self.log(path, &rerun::Scalars::single(value));
    }
}
