//! Hooks to time or count a controller's work from inside the control loop.
//!
//! [`Probed`] wraps any controller and tells a [`Probe`] just before and just after
//! each step and each end-of-trial update, so a firmware can read a cycle counter
//! around exactly the controller's work, in the real loop, without a second copy of
//! it. With `()` as the probe, or empty hooks, it compiles to the bare controller.
//!
//! ```
//! use ssrl_nostd::rand_core::SeedableRng;
//! use ssrl_nostd::probe::{Probe, Probed};
//! use ssrl_nostd::{Config, Controller, DefaultRng};
//! use ssrl_nostd::paper::PaperLearner;
//!
//! #[derive(Default)]
//! struct Count { steps: u32, updates: u32 }
//! impl Probe for Count {
//!     fn after_step(&mut self) { self.steps += 1 }
//!     fn after_update(&mut self) { self.updates += 1 }
//! }
//!
//! let mut rng = DefaultRng::seed_from_u64(1);
//! let mut learner = PaperLearner::new(Config::PAPER, &mut rng)?;
//! let mut count = Count::default();
//! let mut probed = Probed::new(&mut learner, &mut count);
//! probed.step(&[true; 19], &mut rng, &mut ());
//! probed.end_trial(0.5)?;
//! assert_eq!((count.steps, count.updates), (1, 1));
//! # Ok::<(), ssrl_nostd::Error>(())
//! ```

use rand_core::Rng;

use crate::{Controller, Error, Inputs, StepObserver, TrialReport};

/// Sees a controller's work from inside the control loop. Every method does nothing
/// by default; `()` is the probe that sees nothing.
pub trait Probe {
    /// Just before the controller's step (sampling, tanh, traces).
    #[inline(always)]
    fn before_step(&mut self) {}
    /// Just after it.
    #[inline(always)]
    fn after_step(&mut self) {}
    /// Just before the end-of-trial update (Eq. 3, 5, 6 and the window).
    #[inline(always)]
    fn before_update(&mut self) {}
    /// Just after it (also when the update was refused).
    #[inline(always)]
    fn after_update(&mut self) {}
}

impl Probe for () {}

/// A controller that tells a [`Probe`] when its inner controller steps and updates.
pub struct Probed<'a, C, P> {
    inner: &'a mut C,
    probe: &'a mut P,
}

impl<'a, C, P> Probed<'a, C, P> {
    /// Wraps `inner`, reporting to `probe`.
    pub fn new(inner: &'a mut C, probe: &'a mut P) -> Self {
        Probed { inner, probe }
    }
}

impl<const I: usize, const O: usize, C: Controller<I, O>, P: Probe> Controller<I, O>
    for Probed<'_, C, P>
{
    fn begin_trial<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        self.inner.begin_trial(rng);
    }

    #[inline(always)]
    fn step<X: Inputs<I> + ?Sized, R: Rng + ?Sized, Obs: StepObserver<I, O>>(
        &mut self,
        inputs: &X,
        rng: &mut R,
        observer: &mut Obs,
    ) -> [f32; O] {
        self.probe.before_step();
        let out = self.inner.step(inputs, rng, observer);
        self.probe.after_step();
        out
    }

    #[inline(always)]
    fn end_trial(&mut self, reward: f32) -> Result<TrialReport, Error> {
        self.probe.before_update();
        let report = self.inner.end_trial(reward);
        self.probe.after_update();
        report
    }
}
