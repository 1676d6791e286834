//! The sliding window of recent rewards that gives the expected reward r̄ (paper §III-C).

use heapless::HistoryBuf;

/// A FIFO of the `W` most recent rewards, every slot zero at the start of a lifetime;
/// its mean is always taken over all `W` slots, so early expectations stay near 0.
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
    const NOT_EMPTY: () = assert!(W > 0, "a reward window needs at least one slot");

    /// A window of `W` zeros.
    pub fn new() -> Self {
        let () = Self::NOT_EMPTY;
        RewardWindow {
            slots: HistoryBuf::new_with(0.0),
        }
    }

    /// The mean over all `W` slots, summed in storage order (deterministic).
    pub fn mean(&self) -> f32 {
        self.slots.as_slice().iter().sum::<f32>() / W as f32
    }

    /// Pushes the newest reward; the oldest drops out.
    pub fn push(&mut self, reward: f32) {
        self.slots.write(reward);
    }

    /// The rewards from the oldest to the newest.
    pub fn oldest_first(&self) -> impl Iterator<Item = &f32> {
        self.slots.oldest_ordered()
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
