//! Faults: a worker that exits, stalls past its deadline, sends a malformed message or speaks
//! another protocol version is dropped with a logged reason, and the tiles it had in flight
//! go back to the front of the queue for the others.

use std::time::{Duration, Instant};

use super::coordinator::{Coordinator, Kind, State};
use super::job::{Job, JobKind};

impl Coordinator {
    pub(super) fn drop_worker(&mut self, id: usize, reason: String) {
        let Some(s) = self.slots.get_mut(id) else { return };
        if s.state == State::Dead {
            return;
        }
        s.state = State::Dead;
        let status = match &mut s.kind {
            // A refused worker exits by itself after saying why: give it a moment.
            Kind::Remote(link) if reason.starts_with("refused") => link.close(None, Duration::from_secs(2)),
            Kind::Remote(link) => link.exit_status().unwrap_or_else(|| link.kill()),
            Kind::Local(_) => String::new(),
        };
        let mut jobs: Vec<Job> =
            s.in_flight.drain().map(|(j, _)| j).filter(|j| j.generation == self.queue.generation).collect();
        jobs.sort_by_key(|j| (matches!(j.kind, JobKind::Pass { .. }), j.tile));
        self.retraced_tiles += jobs.len() as u64;
        let n = jobs.len();
        self.queue.retry.extend(jobs);
        s.stats.alive = false;
        s.stats.in_flight = 0;
        s.stats.dropped = Some(reason.clone());
        let line =
            format!("worker {id} `{}` dropped: {reason} ({status}); its {n} tiles go to the others", s.stats.label);
        self.shared.log(line);
        if self.slots.iter().all(|s| s.state == State::Dead) {
            self.shared.log("no workers left: the frame cannot finish".into());
        }
        self.publish_stats(true);
    }

    pub(super) fn check_deadlines(&mut self) {
        let now = Instant::now();
        let mut late = Vec::new();
        for (id, s) in self.slots.iter().enumerate() {
            if !matches!(s.kind, Kind::Remote(_)) || s.state == State::Dead {
                continue;
            }
            // The hello is a few bytes: a worker silent that long from its start never ran
            // (a wrong command, no `freeform` on the remote PATH, a login prompt).
            if !s.hello_done && now - s.waiting_since > self.config.stall_timeout {
                let t = self.config.stall_timeout.as_secs_f64();
                late.push((
                    id,
                    format!("did not answer the hello within {t:.1} s (does the command run `freeform worker`?)"),
                ));
            } else if s.state == State::Starting && now - s.waiting_since > self.config.upload_timeout {
                late.push((id, format!("stalled: not ready after {:.1} s", self.config.upload_timeout.as_secs_f64())));
            } else if let Some(oldest) = s.in_flight.values().min() {
                let since = (*oldest).max(s.last_heard);
                if now - since > self.config.stall_timeout {
                    late.push((id, format!("stalled: no answer for {:.1} s", (now - since).as_secs_f64())));
                }
            }
        }
        for (id, r) in late {
            self.drop_worker(id, r);
        }
    }
}
