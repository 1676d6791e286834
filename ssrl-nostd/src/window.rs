//! The sliding window of recent rewards that gives the expected reward r̄ (paper §III-C).

use heapless::HistoryBuf;

/// A FIFO of the `W` most recent rewards, every slot zero at the start of a lifetime;
/// its mean is always taken over all `W` slots, so early expectations stay near 0.
///
/// Slots not yet written are zeros kept implicit: an empty window costs no writes and
/// is built by a `const fn`, and its mean is the same number a buffer of `W` written
/// zeros would give (the zeros sit after the rewards in storage order, and adding +0
/// changes no sum).
///
/// ```
/// use ssrl_nostd::RewardWindow;
///
/// let mut window = RewardWindow::<4>::new();
/// assert_eq!(window.mean(), 0.0);
/// window.push(1.0);
/// assert_eq!(window.mean(), 0.25); // (1 + 0 + 0 + 0) / 4
/// for r in [2.0, 3.0, 4.0, 5.0] {
///     window.push(r);
/// }
/// assert!(window.oldest_first().eq([2.0, 3.0, 4.0, 5.0].iter()));
/// ```
#[derive(Clone, Debug)]
pub struct RewardWindow<const W: usize> {
    slots: HistoryBuf<f32, W>,
}

impl<const W: usize> RewardWindow<W> {
    /// A window of `W` zeros (`W` = 0 does not compile).
    pub const fn new() -> Self {
        RewardWindow {
            slots: HistoryBuf::new(),
        }
    }

    /// Back to `W` zeros, in place.
    pub fn reset(&mut self) {
        self.slots.clear();
    }

    /// The mean over all `W` slots, summed in storage order (deterministic).
    pub fn mean(&self) -> f32 {
        self.slots.as_slice().iter().sum::<f32>() / W as f32
    }

    /// Pushes the newest reward; the oldest drops out.
    pub fn push(&mut self, reward: f32) {
        self.slots.write(reward);
    }

    /// The `W` slots from the oldest to the newest (zeros first until `W` rewards came).
    pub fn oldest_first(&self) -> impl Iterator<Item = &f32> {
        core::iter::repeat_n(&0.0, W - self.slots.len()).chain(self.slots.oldest_ordered())
    }

    /// The number of slots, `W`.
    pub const fn len(&self) -> usize {
        W
    }

    /// Always `false`: a window has at least one slot.
    pub const fn is_empty(&self) -> bool {
        false
    }
}

impl<const W: usize> Default for RewardWindow<W> {
    fn default() -> Self {
        Self::new()
    }
}
