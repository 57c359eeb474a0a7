//! The rows built and not sent yet, and where the tree log's rows go.

use rerun::EntityPath;

use super::MAX_ROWS;
use crate::recording::batch::Batch;
use crate::recording::columns::Columns;
use crate::recording::recorder::RecorderStats;
use crate::recording::writer::Writer;

/// The growing tree's rows built and not sent yet, per cell entity (shared
/// by every tree of a run): a tree's last rows of an entity wait for the
/// next trees' rows of the same entity, so that a run of many trees sends
/// about one chunk per [`MAX_ROWS`] rows of an entity rather than one per
/// entity and tree (a chunk's fixed cost in the file sink is about that of
/// 100 KB of rows). An entity's batch goes out at [`MAX_ROWS`] rows, the
/// biggest ones (down to half) when they hold over [`OUTBOX_BYTES`], and
/// all at [`Outbox::send_all`] (each checkpoint, the run's end).
#[derive(Debug, Default)]
pub(crate) struct Outbox {
    /// Per entity: its path, its batch, the batch's bytes when last counted.
    batches: Vec<(EntityPath, Batch, usize)>,
    /// The sum of the counted bytes.
    bytes: usize,
}

/// The most bytes of rows the outbox holds (all of it goes out above).
pub(crate) const OUTBOX_BYTES: usize = 8 * 1024 * 1024;

impl Outbox {
    /// The batch of cell entity `k` (at `path`).
    pub fn batch(&mut self, k: usize, path: &EntityPath) -> &mut Batch {
        if self.batches.len() <= k {
            self.batches
                .resize_with(k + 1, || (EntityPath::root(), Batch::default(), 0));
        }
        let slot = &mut self.batches[k];
        if slot.1.is_empty() {
            slot.0 = path.clone();
        }
        &mut slot.1
    }

    /// Sends entity `i`'s batch.
    fn send(&mut self, w: &Writer, i: usize) {
        let (path, batch, bytes) = &mut self.batches[i];
        w.send_batch(path, std::mem::take(batch));
        self.bytes -= std::mem::take(bytes);
    }

    /// After rows were added to entity `k`'s batch: sends it if full, and
    /// the biggest batches if they hold too much.
    pub fn sent(&mut self, w: &Writer, k: usize) {
        let Some((_, batch, counted)) = self.batches.get_mut(k) else {
            return;
        };
        let (rows, now) = (batch.len(), batch.bytes());
        self.bytes = self.bytes - *counted + now;
        *counted = now;
        if rows >= MAX_ROWS {
            self.send(w, k);
        }
        if self.bytes <= OUTBOX_BYTES {
            return;
        }
        // The biggest batches go out, down to half the bound.
        let mut order: Vec<(usize, usize)> = (self.batches.iter().map(|b| b.2))
            .enumerate()
            .map(|(i, b)| (b, i))
            .collect();
        order.sort_unstable_by(|a, b| b.cmp(a));
        for (_, i) in order {
            if self.bytes <= OUTBOX_BYTES / 2 {
                break;
            }
            self.send(w, i);
        }
    }

    /// Sends every batch.
    pub fn send_all(&mut self, w: &Writer) {
        for i in 0..self.batches.len() {
            if !self.batches[i].1.is_empty() {
                self.send(w, i);
            }
        }
    }
}

/// Where the tree log's rows go: the writer, the columns (none when Rerun's
/// datatypes are not the expected ones), the region names, the counters,
/// the outbox.
pub(crate) struct Out<'a> {
    /// The writer.
    pub w: &'a Writer,
    /// The columns.
    pub cols: Option<&'a Columns>,
    /// The formula's region names (the `label` dictionary).
    pub props: &'a [String],
    /// The counters.
    pub stats: &'a mut RecorderStats,
    /// The rows built, not sent yet.
    pub outbox: &'a mut Outbox,
}
