//! The system a run steps, borrowed or shared.

use std::sync::Arc;

use phs_core::Phs;

/// The system a run steps: borrowed for the run
/// ([`Simulation::with_sink`](crate::Simulation::with_sink)), or shared with it
/// ([`Simulation::shared_with_sink`](crate::Simulation::shared_with_sink)): a run that outlives
/// every borrow, such as a controller held by Python or C.
#[derive(Clone)]
pub(super) enum SystemRef<'a> {
    Borrowed(&'a Phs),
    Shared(Arc<Phs>),
}

impl std::ops::Deref for SystemRef<'_> {
    type Target = Phs;
    #[inline]
    fn deref(&self) -> &Phs {
        match self {
            SystemRef::Borrowed(s) => s,
            SystemRef::Shared(s) => s,
        }
    }
}
