//! Where the time of a learning step goes, for profiling. With the `section-timing` feature,
//! [`Learner::step`](crate::Learner::step) reads the time-stamp counter (x86-64; a monotonic
//! clock in nanoseconds elsewhere) at the boundaries of its parts and adds the differences to
//! totals kept per thread; `section_ticks` reads them. Without the feature the marks compile
//! to nothing. The reads cost a few nanoseconds each and hold back the out-of-order overlap of
//! neighbouring parts, so the totals are shares of a slightly slower step.

/// The parts of a learning step, in the order it runs them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(usize)]
pub(crate) enum Section {
    /// Input checks and the trial's bookkeeping.
    Checks,
    /// The critics' degrees at `x_{k+1}` (`fire_pair`, φ − c_j per critic, φ̇ shared).
    FireCritics,
    /// The critics' values and ∇ₓW at `x_{k+1}` (the Jacobian kernel).
    CriticValues,
    /// The critics' factored features at `x_{k+1}`.
    Features,
    /// The process model's prediction and Jacobian at `(x_k, u_k)`.
    Model,
    /// The actor's gain and update.
    ActorUpdate,
    /// The process model's update.
    ModelUpdate,
    /// The rewards and the TD(λ) passes of every critic.
    Critics,
    /// The actor at `x_{k+1}` and the exploration draw.
    NextAction,
}

/// The names of the sections, in order (the order of [`section_ticks`]).
#[cfg(feature = "section-timing")]
pub const SECTION_NAMES: [&str; 9] = [
    "checks and bookkeeping",
    "critics' degrees at x_{k+1}",
    "critics' values and gradients at x_{k+1}",
    "critics' features at x_{k+1}",
    "process model at (x_k, u_k)",
    "actor update",
    "process model update",
    "rewards and TD(lambda) passes",
    "actor at x_{k+1} and exploration",
];

#[cfg(feature = "section-timing")]
mod timing {
    use std::cell::Cell;

    thread_local! {
        static TICKS: [Cell<u64>; 9] = const { [const { Cell::new(0) }; 9] };
        static LAST: Cell<u64> = const { Cell::new(0) };
    }

    #[inline(always)]
    #[allow(unsafe_code)]
    pub(super) fn now() -> u64 {
        #[cfg(target_arch = "x86_64")]
        {
            // SAFETY: `rdtsc` is available on every x86-64 CPU.
            unsafe { std::arch::x86_64::_rdtsc() }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            use std::sync::OnceLock;
            use std::time::Instant;
            static ORIGIN: OnceLock<Instant> = OnceLock::new();
            ORIGIN.get_or_init(Instant::now).elapsed().as_nanos() as u64
        }
    }

    pub(super) fn start() {
        LAST.with(|last| last.set(now()));
    }

    pub(super) fn mark(section: usize) {
        let now = now();
        let since = LAST.with(|last| now.wrapping_sub(last.replace(now)));
        TICKS.with(|ticks| ticks[section].set(ticks[section].get() + since));
    }

    pub(super) fn take() -> [u64; 9] {
        TICKS.with(|ticks| ticks.each_ref().map(|t| t.replace(0)))
    }
}

/// Starts the timing of a step.
#[inline(always)]
pub(crate) fn start() {
    #[cfg(feature = "section-timing")]
    timing::start();
}

/// Ends `section` (begun at the last mark or start).
#[inline(always)]
pub(crate) fn mark(section: Section) {
    #[cfg(feature = "section-timing")]
    timing::mark(section as usize);
    #[cfg(not(feature = "section-timing"))]
    let _ = section;
}

/// The time spent in each section of the learning steps this thread ran since the last call,
/// in time-stamp-counter ticks (x86-64) or nanoseconds, in the order of [`SECTION_NAMES`];
/// resets the totals.
#[cfg(feature = "section-timing")]
pub fn section_ticks() -> [u64; 9] {
    timing::take()
}
