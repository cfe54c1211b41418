//! Per-stage counts of the ray queries, for `freeform trace --stats`: where a ray's time goes
//! (BVH nodes, sub-patch boxes, corner tests, Newton, the subdivision fallback, trims). Off by
//! default, when an event costs one relaxed load and a predictable branch; while on, counts go
//! to shared atomics, so a counted run is slower and is never the timed one.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering::Relaxed};

/// What is counted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Event {
    /// An inner BVH node whose four boxes were tested.
    BvhNode,
    /// A sub-patch whose box the ray entered (its intersection was attempted).
    SubPatch,
    /// A sub-patch that passed the corner test (Newton starts on it).
    CornerPass,
    /// A Newton solve started from a corner-test guess.
    NewtonStart,
    /// ... that did not converge.
    NewtonFail,
    /// A ruled patch's sub-patch solved by elimination ([`crate::intersect::ruled`]).
    Ruled,
    /// An entry to the subdivision fallback.
    Fallback,
    /// Why a sub-patch went on past Newton (to the ruled solve or the subdivision): Newton
    /// did not converge ...
    PastNewtonFailed,
    /// ... it converged to no hit inside a piece the ray may cross more than once ...
    PastNewtonFolding,
    /// ... or to a closest hit on such a piece, which a closer root might hide ...
    PastNewtonConfirm,
    /// ... or, on a piece the ray crosses at most once, to a root far outside it.
    PastNewtonLeft,
    /// A node of the fallback's recursion.
    FallbackNode,
    /// A trim classification of a hit.
    TrimLookup,
    /// A triangle tested.
    Triangle,
}

impl Event {
    pub const ALL: [Event; 14] = [
        Event::BvhNode,
        Event::SubPatch,
        Event::CornerPass,
        Event::NewtonStart,
        Event::NewtonFail,
        Event::Ruled,
        Event::Fallback,
        Event::PastNewtonFailed,
        Event::PastNewtonFolding,
        Event::PastNewtonConfirm,
        Event::PastNewtonLeft,
        Event::FallbackNode,
        Event::TrimLookup,
        Event::Triangle,
    ];

    pub fn label(self) -> &'static str {
        match self {
            Event::BvhNode => "BVH nodes visited",
            Event::SubPatch => "sub-patch boxes hit",
            Event::CornerPass => "corner tests passed",
            Event::NewtonStart => "Newton starts",
            Event::NewtonFail => "Newton failures",
            Event::Ruled => "ruled-patch solves",
            Event::Fallback => "fallback entries",
            Event::PastNewtonFailed => "past Newton: it failed",
            Event::PastNewtonFolding => "past Newton: no hit, may fold",
            Event::PastNewtonConfirm => "past Newton: confirming a hit",
            Event::PastNewtonLeft => "past Newton: it left the piece",
            Event::FallbackNode => "fallback nodes",
            Event::TrimLookup => "trim look-ups",
            Event::Triangle => "triangles tested",
        }
    }
}

static ENABLED: AtomicBool = AtomicBool::new(false);
static COUNTS: [AtomicU64; Event::ALL.len()] = [const { AtomicU64::new(0) }; Event::ALL.len()];

/// Counts one `event` if counting is on.
#[inline(always)]
pub fn count(event: Event) {
    if ENABLED.load(Relaxed) {
        COUNTS[event as usize].fetch_add(1, Relaxed);
    }
}

/// Counts every query from now until [`finish`], starting from zero.
pub fn start() {
    for c in &COUNTS {
        c.store(0, Relaxed);
    }
    ENABLED.store(true, Relaxed);
}

/// Stops counting and returns the counts since [`start`], in the order of [`Event::ALL`].
pub fn finish() -> [u64; Event::ALL.len()] {
    ENABLED.store(false, Relaxed);
    std::array::from_fn(|i| COUNTS[i].load(Relaxed))
}
