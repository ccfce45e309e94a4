//! The scheduling of the parallel reader: which thread parses which block. This thread reads
//! every block and queues it for a helper thread a few ahead, parsing the ones that find the
//! queue full; an input of one block is parsed here alone.
//!
//! Blocks are parsed by `parse.rs` and handed in to the in-order merge of `merge.rs`; a panic
//! of the helper ends the read there ([`StopOnPanic`]).

use std::io::Read;
use std::sync::mpsc;

use super::merge::{hand_in, next_buffer, Shared};
use super::parse::{parse_block, Ctx, Parsed};
use crate::error::Error;
use crate::io::blocks::{Block, BlockReader};

/// The error when the helper thread is gone (it panicked; the scope re-raises the panic).
fn helper_gone(name: &str) -> Error {
    Error::io(name, std::io::Error::other("block parser thread stopped"))
}

/// The input's name, as used in messages.
fn source_name(turns: &Shared) -> String {
    turns
        .0
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .merge
        .name
        .clone()
}

/// Reads and merges every block: on this thread alone when the input is one block, else with
/// two parsing threads. The outcome is in `turns`.
pub(super) fn read_blocks<R: Read>(cx: &Ctx, turns: &Shared, reader: &mut BlockReader<R>) {
    let name = source_name(turns);
    let io = |e| Error::io(&name, e);
    let mut first = Block::new();
    let mut second = Block::new();
    match reader.next_block(&mut first) {
        Ok(true) => {}
        Ok(false) => return,
        Err(e) => {
            hand_in(turns, 0, Err(io(e)));
            return;
        }
    }
    match reader.next_block(&mut second) {
        Ok(true) => two_threads(cx, turns, reader, first, second),
        last => {
            let mut parsed = Parsed::default();
            parse_block(first.text(), cx, &mut parsed);
            if hand_in(turns, 0, Ok(parsed)) {
                if let Err(e) = last {
                    hand_in(turns, 1, Err(io(e)));
                }
            }
        }
    }
}

/// The parallel read on two threads, this one and a helper: blocks in file order are
/// numbered; this thread reads every block and queues it for the helper, a few ahead, and
/// when the helper's queue is full parses the block itself. A parsed block is merged when its
/// turn comes, by whichever thread hands in the block before it (copying its rows into the
/// columns, at the same time as the other thread parses). So both threads stay busy on the
/// two cores with no third one: a reading thread of its own would take a core from a parser
/// whenever it ran, and a parser waiting for the other's turn would sit idle. When no helper
/// thread can be started (a process limit), this thread parses every block itself.
fn two_threads<R: Read>(
    cx: &Ctx,
    turns: &Shared,
    reader: &mut BlockReader<R>,
    first: Block,
    second: Block,
) {
    /// Blocks queued for the helper beyond the one it is parsing.
    const AHEAD: usize = 2;
    let name = source_name(turns);
    let io = |e| Error::io(&name, e);
    std::thread::scope(|s| {
        let (free_tx, free_rx) = mpsc::channel::<Block>();
        let (job_tx, job_rx) = mpsc::sync_channel::<(usize, Block)>(AHEAD);
        // Without a helper (no thread could be started), this thread parses every block.
        let helper = std::thread::Builder::new().spawn_scoped(s, move || {
            let _stop = StopOnPanic(turns);
            for (seq, block) in job_rx {
                let Some(mut parsed) = next_buffer(turns, false) else {
                    break;
                };
                parse_block(block.text(), cx, &mut parsed);
                let go = hand_in(turns, seq, Ok(parsed));
                // The reader may be done and gone; the buffer is then simply dropped.
                let _ = free_tx.send(block);
                if !go {
                    break;
                }
            }
        });
        let alone = helper.is_err();
        // A block buffer free for the next read: the last one this thread parsed.
        let mut own = None;
        let mut firsts = [first, second].into_iter();
        for seq in 0.. {
            let block = match firsts.next() {
                Some(block) => block,
                None => {
                    let mut block = own
                        .take()
                        .or_else(|| free_rx.try_recv().ok())
                        .unwrap_or_else(Block::new);
                    match reader.next_block(&mut block) {
                        Ok(true) => block,
                        Ok(false) => return,
                        Err(e) => {
                            hand_in(turns, seq, Err(io(e)));
                            return;
                        }
                    }
                }
            };
            let queued = if alone {
                Err(mpsc::TrySendError::Full((seq, block)))
            } else {
                job_tx.try_send((seq, block))
            };
            match queued {
                Ok(()) => {}
                Err(mpsc::TrySendError::Full((_, block))) => {
                    let Some(mut parsed) = next_buffer(turns, true) else {
                        return;
                    };
                    parse_block(block.text(), cx, &mut parsed);
                    if !hand_in(turns, seq, Ok(parsed)) {
                        return;
                    }
                    own = Some(block);
                }
                Err(mpsc::TrySendError::Disconnected(_)) => {
                    hand_in(turns, seq, Err(helper_gone(&name)));
                    return;
                }
            }
        }
    });
}

/// Ends the read if the helper thread panics, so that the other thread never waits for a
/// turn that cannot come (the scope then re-raises the panic).
struct StopOnPanic<'a, 'b, 'c>(&'a Shared<'b, 'c>);

impl Drop for StopOnPanic<'_, '_, '_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            let (lock, cv) = self.0;
            let mut t = lock.lock().unwrap_or_else(|e| e.into_inner());
            if t.error.is_none() {
                t.error = Some(helper_gone(&t.merge.name));
            }
            cv.notify_all();
        }
    }
}
