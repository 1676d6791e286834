//! Deterministic budgets: a cost counter (SysTick in QEMU, DWT CYCCNT on silicon),
//! a [`Probe`] that times every control step and update with it, and the stack's
//! high-water mark over cortex-m-rt's start-up paint.

use ssrl_nostd::probe::Probe;

/// SysTick counts down over 24 bits.
#[cfg(feature = "qemu")]
const SYST_MASK: u32 = 0x00ff_ffff;

/// Starts the counter: SysTick free-running from the processor clock in QEMU (under
/// `-icount shift=0` it advances 0.168 ticks per instruction), DWT CYCCNT on silicon
/// (QEMU reads it as 0).
pub fn start(core: &mut cortex_m::Peripherals) {
    #[cfg(feature = "qemu")]
    {
        use cortex_m::peripheral::syst::SystClkSource;
        core.SYST.set_clock_source(SystClkSource::Core);
        core.SYST.set_reload(SYST_MASK);
        core.SYST.clear_current();
        core.SYST.enable_counter();
    }
    #[cfg(not(feature = "qemu"))]
    {
        core.DCB.enable_trace();
        core.DWT.enable_cycle_counter();
    }
}

/// The counter now.
#[inline(always)]
pub fn now() -> u32 {
    #[cfg(feature = "qemu")]
    {
        cortex_m::peripheral::SYST::get_current()
    }
    #[cfg(not(feature = "qemu"))]
    {
        cortex_m::peripheral::DWT::cycle_count()
    }
}

/// Ticks from `start` to `end`. A measured span is far shorter than one wrap
/// (2²⁴ ticks ≈ 100 M instructions in QEMU; 2³² cycles on silicon).
#[inline(always)]
pub fn elapsed(start: u32, end: u32) -> u32 {
    #[cfg(feature = "qemu")]
    {
        start.wrapping_sub(end) & SYST_MASK
    }
    #[cfg(not(feature = "qemu"))]
    {
        end.wrapping_sub(start)
    }
}

/// Instructions the calibration loop executes: `CALIBRATION_LOOPS` × (subs + bne).
pub const CALIBRATION_INSTRUCTIONS: u32 = 2 * CALIBRATION_LOOPS;
const CALIBRATION_LOOPS: u32 = 100_000;

/// Ticks the calibration loop takes: turns ticks into instructions in QEMU (and into
/// cycles per instruction on silicon).
#[inline(never)]
pub fn calibrate() -> u32 {
    let begin = now();
    calibration_loop();
    elapsed(begin, now())
}

/// The calibration loop: [`CALIBRATION_INSTRUCTIONS`] instructions, whatever clock
/// times it (this module's, the FIL binaries' 64-bit SysTick count).
#[inline(always)]
pub fn calibration_loop() {
    // SAFETY: a register-only countdown loop; touches no memory and no stack.
    unsafe {
        core::arch::asm!(
            "2:",
            "subs {n}, #1",
            "bne 2b",
            n = inout(reg) CALIBRATION_LOOPS => _,
            options(nomem, nostack),
        );
    }
}

/// Count, sum, minimum and maximum of some ticks.
#[derive(Clone, Copy, Debug, Default)]
pub struct Stats {
    /// How many spans.
    pub count: u32,
    /// Their sum.
    pub sum: u64,
    /// The shortest.
    pub min: u32,
    /// The longest.
    pub max: u32,
}

impl Stats {
    fn add(&mut self, ticks: u32) {
        self.min = if self.count == 0 {
            ticks
        } else {
            self.min.min(ticks)
        };
        self.max = self.max.max(ticks);
        self.count = self.count.saturating_add(1);
        self.sum = self.sum.saturating_add(u64::from(ticks));
    }
}

/// Times every control step and every end-of-trial update of the self-test.
#[derive(Default)]
pub struct CostProbe {
    mark: u32,
    /// Control steps (sampling, tanh, traces).
    pub step: Stats,
    /// End-of-trial updates (Eq. 3, 5, 6, window).
    pub update: Stats,
}

impl Probe for CostProbe {
    #[inline(always)]
    fn before_step(&mut self) {
        self.mark = now();
    }
    #[inline(always)]
    fn after_step(&mut self) {
        self.step.add(elapsed(self.mark, now()));
    }
    #[inline(always)]
    fn before_update(&mut self) {
        self.mark = now();
    }
    #[inline(always)]
    fn after_update(&mut self) {
        self.update.add(elapsed(self.mark, now()));
    }
}

/// How deep the stack has gone: cortex-m-rt's `paint-stack` feature fills the whole
/// stack region with [`STACK_PAINT_VALUE`](cortex_m_rt::STACK_PAINT_VALUE) before
/// `main`, so the lowest word that no longer holds it is the deepest the stack has
/// reached since reset, start-up included.
pub mod stack {
    use cortex_m_rt::STACK_PAINT_VALUE;

    unsafe extern "C" {
        /// The lowest address of the stack region (cortex-m-rt's linker script).
        static _stack_end: u32;
        /// Top of the stack, where the stack pointer starts (cortex-m-rt).
        static _stack_start: u32;
    }

    /// Top of the stack, the address the stack pointer starts at.
    pub fn top() -> usize {
        (&raw const _stack_start) as usize
    }

    /// The current stack pointer.
    #[inline(always)]
    pub fn pointer() -> usize {
        cortex_m::register::msp::read() as usize
    }

    /// The lowest stack address written since reset: the first word from the bottom
    /// of the stack region that no longer holds the paint.
    #[inline(never)]
    pub fn lowest_used() -> usize {
        let mut p = (&raw const _stack_end).cast::<u32>();
        let end = top();
        // SAFETY: word-aligned reads of initialised RAM (painted at start-up) between
        // the stack region's two linker-script bounds.
        while (p as usize) < end && unsafe { p.read_volatile() } == STACK_PAINT_VALUE {
            p = unsafe { p.add(1) };
        }
        p as usize
    }
}
