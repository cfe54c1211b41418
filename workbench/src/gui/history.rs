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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gui::doc::Document;

    fn state(shininess: f64) -> DocState {
        let mut d = Document::new(import::default_scene(), None, Vec::new());
        d.materials[0].bsdf =
            renderer::material::bsdf::Bsdf::Phong { diffuse: glam::DVec3::ONE, specular: glam::DVec3::ZERO, shininess };
        d.state()
    }

    #[test]
    fn the_saved_state_is_unmodified_whichever_way_it_is_reached() {
        let mut h = History::default();
        assert!(!h.is_modified());
        h.record("a".into(), ("material", 0), state(1.0), false);
        h.mark_saved();
        assert!(!h.is_modified());
        assert!(h.undo(state(2.0)) == Some(state(1.0)));
        assert!(h.is_modified(), "before the save");
        assert!(h.redo(state(1.0)) == Some(state(2.0)));
        assert!(!h.is_modified(), "back at the save");
        // Undone past the save, then another edit: the saved state cannot come back by redo.
        h.undo(state(2.0));
        h.record("b".into(), ("material", 0), state(1.0), false);
        assert!(h.is_modified() && h.redo_label().is_none());
    }

    #[test]
    fn edits_of_one_field_during_a_drag_are_one_step() {
        let mut h = History::default();
        h.record("a".into(), ("material", 0), state(1.0), true);
        h.record("a".into(), ("material", 0), state(2.0), true);
        h.record("light".into(), ("light", 0), state(3.0), true);
        h.close();
        h.record("light".into(), ("light", 0), state(4.0), false);
        // Three steps: the drag of material 0, the light, the light again after the release.
        assert!(h.undo(state(5.0)) == Some(state(4.0)));
        assert!(h.undo(state(4.0)) == Some(state(3.0)));
        assert!(h.undo(state(3.0)) == Some(state(1.0)), "the drag's state before it began");
        assert!(h.undo_label().is_none());
    }
}
