//! Undo and redo over parameter edits, by snapshots.
//!
//! After every UI pass the workbench offers its current parameters with [`UndoStack::observe`].
//! A change becomes one undo step once the edit settles: while a slider is being dragged (any
//! pointer button held) the changes accumulate, so a whole drag is undone at once.

/// Snapshots of `T` before each settled edit.
#[derive(Debug, Clone)]
pub struct UndoStack<T> {
    undo: Vec<T>,
    redo: Vec<T>,
    /// The state the last settled edit left, the one an undo returns from.
    settled: T,
    limit: usize,
}

impl<T: Clone + PartialEq> UndoStack<T> {
    /// Starts from `initial`; keeps at most `limit` steps.
    pub fn new(initial: T, limit: usize) -> Self {
        UndoStack { undo: Vec::new(), redo: Vec::new(), settled: initial, limit: limit.max(1) }
    }

    /// Offers the current state. While `editing` (a drag is in progress) nothing is recorded;
    /// once it settles and differs from the last settled state, that state becomes one undo step
    /// and the redo history is dropped. Returns whether a step was recorded.
    pub fn observe(&mut self, current: &T, editing: bool) -> bool {
        if editing || *current == self.settled {
            return false;
        }
        let before = std::mem::replace(&mut self.settled, current.clone());
        self.undo.push(before);
        if self.undo.len() > self.limit {
            self.undo.remove(0);
        }
        self.redo.clear();
        true
    }

    /// The state to return to, if there is one; `current` becomes redoable.
    pub fn undo(&mut self, current: &T) -> Option<T> {
        let previous = self.undo.pop()?;
        self.redo.push(current.clone());
        self.settled = previous.clone();
        Some(previous)
    }

    pub fn redo(&mut self, current: &T) -> Option<T> {
        let next = self.redo.pop()?;
        self.undo.push(current.clone());
        self.settled = next.clone();
        Some(next)
    }

    /// Forgets the history and starts again from `state` (a scene was loaded).
    pub fn reset(&mut self, state: T) {
        self.undo.clear();
        self.redo.clear();
        self.settled = state;
    }

    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn undo_returns_each_settled_state_and_redo_replays_them() {
        let mut s = UndoStack::new(0, 100);
        assert!(s.observe(&1, false));
        assert!(s.observe(&2, false));
        assert_eq!(s.undo(&2), Some(1));
        assert_eq!(s.undo(&1), Some(0));
        assert_eq!(s.undo(&0), None, "nothing before the first state");
        assert_eq!(s.redo(&0), Some(1));
        assert_eq!(s.redo(&1), Some(2));
        assert_eq!(s.redo(&2), None);
    }

    #[test]
    fn a_drag_is_one_step_however_many_values_it_passes() {
        let mut s = UndoStack::new(0.5f32, 100);
        for v in [0.51, 0.55, 0.6, 0.7, 0.8] {
            assert!(!s.observe(&v, true), "nothing is recorded mid-drag");
        }
        assert!(s.observe(&0.8, false), "the released drag is one step");
        assert_eq!(s.undo(&0.8), Some(0.5), "one undo returns to before the drag");
        assert!(!s.can_undo());
    }

    #[test]
    fn an_unchanged_state_records_nothing() {
        let mut s = UndoStack::new("a", 100);
        assert!(!s.observe(&"a", false));
        assert!(!s.can_undo());
    }

    #[test]
    fn a_new_edit_after_undo_drops_the_redo_history() {
        let mut s = UndoStack::new(0, 100);
        s.observe(&1, false);
        s.observe(&2, false);
        let back = s.undo(&2).unwrap();
        assert!(s.can_redo());
        s.observe(&(back + 10), false);
        assert!(!s.can_redo());
        assert_eq!(s.undo(&11), Some(1));
    }

    #[test]
    fn the_history_is_bounded_by_its_limit() {
        let mut s = UndoStack::new(0, 3);
        for v in 1..=10 {
            s.observe(&v, false);
        }
        let mut undone = Vec::new();
        let mut cur = 10;
        while let Some(v) = s.undo(&cur) {
            undone.push(v);
            cur = v;
        }
        assert_eq!(undone, vec![9, 8, 7]);
    }

    #[test]
    fn an_undone_state_observed_again_is_not_a_new_step() {
        let mut s = UndoStack::new(0, 100);
        s.observe(&1, false);
        let v = s.undo(&1).unwrap();
        assert!(!s.observe(&v, false), "the undone state is the settled state");
        assert!(s.can_redo());
    }
}
