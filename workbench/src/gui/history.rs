//! Undo and redo: the document's state before each edit ([`DocState`]), and which state was
//! saved (the title's `*`). Edits of one field made while a pointer button stays down (a
//! slider's drag) are one step.

use super::doc::DocState;

/// Which field an edit changes: edits of the same one during one drag coalesce.
pub type EditKey = (&'static str, usize);

struct Step {
    label: String,
    key: EditKey,
    /// The state to go back to (on the undo stack: before the edit; on the redo stack: after).
    state: DocState,
    /// Names the state the step leads to (after it, on the undo stack).
    id: u64,
}

#[derive(Default)]
pub struct History {
    undo: Vec<Step>,
    redo: Vec<Step>,
    /// The last step may take more edits of its field.
    open: bool,
    last_id: u64,
    /// The state saved (or opened): 0 before any edit.
    saved: u64,
}

/// At most this many steps are kept.
const MAX_STEPS: usize = 200;

impl History {
    /// Records an edit of `key` that changed the document from `before`; `dragging`: a pointer
    /// button is down, so the next edit of the same field joins this step.
    pub fn record(&mut self, label: String, key: EditKey, before: DocState, dragging: bool) {
        self.redo.clear();
        self.last_id += 1;
        match self.undo.last_mut() {
            Some(s) if self.open && s.key == key => s.id = self.last_id,
            _ => {
                self.undo.push(Step { label, key, state: before, id: self.last_id });
                let extra = self.undo.len().saturating_sub(MAX_STEPS);
                self.undo.drain(..extra);
            }
        }
        self.open = dragging;
    }

    /// No pointer button is down: the next edit is a new step.
    pub fn close(&mut self) {
        self.open = false;
    }

    /// The state before the last edit, given the state now; `None`: nothing to undo.
    pub fn undo(&mut self, now: DocState) -> Option<DocState> {
        self.open = false;
        shift(&mut self.undo, &mut self.redo, now)
    }

    /// The state after the last undone edit, given the state now.
    pub fn redo(&mut self, now: DocState) -> Option<DocState> {
        self.open = false;
        shift(&mut self.redo, &mut self.undo, now)
    }

    pub fn undo_label(&self) -> Option<&str> {
        self.undo.last().map(|s| s.label.as_str())
    }

    pub fn redo_label(&self) -> Option<&str> {
        self.redo.last().map(|s| s.label.as_str())
    }

    fn current(&self) -> u64 {
        self.undo.last().map_or(0, |s| s.id)
    }

    /// True if the document differs from the state saved or opened.
    pub fn is_modified(&self) -> bool {
        self.current() != self.saved
    }

    pub fn mark_saved(&mut self) {
        self.saved = self.current();
        self.open = false;
    }
}

/// Moves the last step of `from` to `to`, where it leads back to `now`; the state it held.
fn shift(from: &mut Vec<Step>, to: &mut Vec<Step>, now: DocState) -> Option<DocState> {
    let mut s = from.pop()?;
    let back = std::mem::replace(&mut s.state, now);
    to.push(s);
    Some(back)
}
