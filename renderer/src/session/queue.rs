//! The order a generation's jobs go out in.

use std::collections::VecDeque;

use super::job::{Job, JobKind, SessionSettings};

/// The order jobs go out in: jobs of dropped workers first, then the preview's tiles, then
/// pass 0 of every tile, pass 1, and so on.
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
        let kind = |phase: u32| match self.preview {
            Some(stride) if phase == 0 => JobKind::Preview { stride },
            _ => JobKind::Pass { pass: phase - first_pass },
        };
        if self.tile >= s.jobs(kind(self.phase)) {
            self.tile = 0;
            self.phase += 1;
        }
        if self.phase >= first_pass + s.passes() {
            return None;
        }
        let kind = kind(self.phase);
        let j = Job { generation: self.generation, tile: self.tile, kind };
        self.tile += 1;
        Some(j)
    }
}
