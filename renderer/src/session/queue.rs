//! The order a generation's jobs go out in.

use std::collections::VecDeque;

use super::job::{Job, JobKind, SessionSettings};

/// The order jobs go out in: jobs of dropped workers first, then the preview of every
/// tile, then pass 0 of every tile, pass 1, and so on.
pub(crate) struct Queue {
    pub retry: VecDeque<Job>,
    pub generation: u64,
    pub preview: Option<u32>,
    pub phase: u32,
    pub tile: u32,
}

impl Queue {
    pub fn next(&mut self, s: &SessionSettings) -> Option<Job> {
        while let Some(j) = self.retry.pop_front() {
            if j.generation == self.generation {
                return Some(j);
            }
        }
        let first_pass = if self.preview.is_some() { 1 } else { 0 };
        if self.tile >= s.tiles() {
            self.tile = 0;
            self.phase += 1;
        }
        if self.phase >= first_pass + s.passes() {
            return None;
        }
        let kind = match self.preview {
            Some(stride) if self.phase == 0 => JobKind::Preview { stride },
            _ => JobKind::Pass { pass: self.phase - first_pass },
        };
        let j = Job { generation: self.generation, tile: self.tile, kind };
        self.tile += 1;
        Some(j)
    }
}
