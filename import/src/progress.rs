//! What a long load is doing now, for a window to show while it waits: the stage (reading,
//! parsing, converting surfaces n of m, a scene file's object k of n, BTF k of n, building),
//! and every stage seen so far. Cloning shares it; [`Progress::default`] records nothing.

use std::sync::{Arc, Mutex, MutexGuard};

/// A stage of the work: `what`, and how far it has come where that is counted.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Stage {
    /// The enclosing step (a scene file's "object 3 of 75"), if any.
    pub outer: String,
    pub what: String,
    pub done: usize,
    /// 0 where the stage is not counted.
    pub total: usize,
}

impl Stage {
    /// One line: `outer: what (done / total)`.
    pub fn line(&self) -> String {
        let mut s = if self.outer.is_empty() { self.what.clone() } else { format!("{}: {}", self.outer, self.what) };
        if self.total > 0 {
            s.push_str(&format!(" ({} / {})", self.done.min(self.total), self.total));
        }
        s
    }

    /// How far the counted stage has come, `0..=1`.
    pub fn fraction(&self) -> Option<f32> {
        (self.total > 0).then(|| self.done.min(self.total) as f32 / self.total as f32)
    }
}

#[derive(Default)]
struct State {
    now: Stage,
    /// When the first stage began.
    start: Option<std::time::Instant>,
    /// Every stage's line as it began, oldest first, with its seconds from the first.
    seen: Vec<(f64, String)>,
}

/// A shared record of a load's progress (see the module's documentation).
#[derive(Clone, Default)]
pub struct Progress(Option<Arc<Mutex<State>>>);

impl Progress {
    /// A progress that records.
    pub fn new() -> Progress {
        Progress(Some(Arc::default()))
    }

    fn state(&self) -> Option<MutexGuard<'_, State>> {
        // A panic elsewhere while holding the lock leaves the record as it was: still readable.
        self.0.as_ref().map(|m| m.lock().unwrap_or_else(|p| p.into_inner()))
    }

    /// A new stage, `total` steps long (0: not counted).
    pub fn stage(&self, what: impl Into<String>, total: usize) {
        if let Some(mut s) = self.state() {
            s.now = Stage { what: what.into(), done: 0, total, outer: std::mem::take(&mut s.now.outer) };
            let start = *s.start.get_or_insert_with(std::time::Instant::now);
            let line = s.now.line();
            s.seen.push((start.elapsed().as_secs_f64(), line));
        }
    }

    /// `done` steps of the current stage are finished.
    pub fn step(&self, done: usize) {
        if let Some(mut s) = self.state() {
            s.now.done = done;
        }
    }

    /// The enclosing step every stage belongs to until the next call ("" for none).
    pub fn outer(&self, outer: impl Into<String>) {
        if let Some(mut s) = self.state() {
            s.now.outer = outer.into();
        }
    }

    /// The stage now (`None` for a progress that records nothing, or before the first stage).
    pub fn now(&self) -> Option<Stage> {
        self.state().map(|s| s.now.clone()).filter(|s| !s.what.is_empty())
    }

    /// Every stage so far, as it began, with its start in seconds from the first's.
    pub fn seen(&self) -> Vec<(f64, String)> {
        self.state().map(|s| s.seen.clone()).unwrap_or_default()
    }
}

/// Without the stage: options print the same whatever their load has reached (a scene file
/// keys the models it read by its options' text).
impl std::fmt::Debug for Progress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Progress")
    }
}

/// Progress is what a load reports, not what it is asked to do: two options differing only in
/// it load the same.
impl PartialEq for Progress {
    fn eq(&self, _: &Progress) -> bool {
        true
    }
}

/// The last component of `path`, as stages name files.
pub fn file_name(path: &std::path::Path) -> String {
    path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stages_are_counted_nested_and_remembered() {
        let p = Progress::new();
        assert_eq!(p.now(), None);
        p.outer("object 2 of 3");
        p.stage("converting surfaces", 40);
        p.step(10);
        let now = p.now().expect("a stage");
        assert_eq!(now.line(), "object 2 of 3: converting surfaces (10 / 40)");
        assert_eq!(now.fraction(), Some(0.25));
        p.outer("");
        p.stage("building", 0);
        assert_eq!(p.now().map(|s| s.line()).as_deref(), Some("building"));
        let seen: Vec<String> = p.seen().into_iter().map(|(_, s)| s).collect();
        assert_eq!(seen, ["object 2 of 3: converting surfaces (0 / 40)", "building"]);
        assert!(p.seen()[0].0 < 1.0 && p.seen()[1].0 >= p.seen()[0].0);
        // A clone is the same record; the default records nothing.
        p.clone().step(3);
        let off = Progress::default();
        off.stage("x", 1);
        assert!(off.now().is_none() && off.seen().is_empty());
    }
}
