//! How a long computation reports its progress without depending on a terminal: the library's
//! loops call a [`Progress`]; the `hexcpg` program draws it as a progress bar, the Python
//! bindings and the tests pass [`Silent`].

/// A sink for a long computation's progress (called from the worker threads).
pub trait Progress: Sync {
    /// A new phase of `total` steps of `unit` (rollouts, episodes), labelled `label`.
    fn start(&self, label: &str, total: u64, unit: &str);
    /// One step done.
    fn inc(&self);
    /// A new label for the current phase (e.g. the generation).
    fn label(&self, _label: &str) {}
    /// A status message beside the count (e.g. the best fitness so far).
    fn message(&self, _text: &str) {}
    /// The phase is over.
    fn finish(&self);
}

/// Reports nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Progress for Silent {
    fn start(&self, _label: &str, _total: u64, _unit: &str) {}
    fn inc(&self) {}
    fn finish(&self) {}
}
