//! Persistence and power cuts (`cargo run --release --features persist --bin persist`
//! in `firmware-example/`): learned state that survives power loss. The learner and its
//! generator saved as a snapshot (`ssrl_nostd::snapshot`) into a power-fail-safe
//! store (`ssrl-store`) every [`SAVE_EVERY`] trials, loaded at boot.
//!
//! At boot the firmware takes, in this order: the store's latest snapshot; else the
//! snapshot baked into the image at build time (`SSRL_INITIAL_SNAPSHOT=file`, read by
//! `build.rs`: a policy trained on the host); else a fresh learner. A snapshot that
//! is refused (damaged, another learner's shape, …) is logged with the reason, and the
//! next source is tried: a refused snapshot changes nothing.
//!
//! The flash: in QEMU (no flash controller) a RAM-backed NOR flash of two 8 KiB
//! sectors in a `static`; on silicon (`rtt`) the STM32F407's sectors 10 and 11
//! (0x080C_0000–0x080F_FFFF, two 128 KiB sectors; `memory.x` keeps the code below
//! them), through stm32f4xx-hal's flash driver.
//!
//! The run in QEMU: [`TRIALS`] trials of the scripted self-test, a save every
//! [`SAVE_EVERY`], and halfway a simulated reset — the learner and its generator
//! overwritten, the store opened anew — after which the boot path must restore the
//! last save. The digest at the end must be the uninterrupted run's (the host test
//! checks it), and each save's and load's instructions are printed.

#![no_std]
#![no_main]

use core::ops::Range;

use cortex_m_rt::entry;
use embedded_storage::nor_flash::NorFlash;
use firmware_example::{finish, learner_in_static, measure, say};
use ssrl_nostd::paper::PaperLearner;
use ssrl_nostd::self_test::{self, SELF_TEST_SEED, ScriptedWorld};
use ssrl_nostd::snapshot;
use ssrl_nostd::{Config, DefaultRng, TrialRng};
use ssrl_store::{BlockingAsync, SnapshotStore, scratch_len};

#[entry]
fn main() -> ! {
    static mut STORE_SCRATCH: [u8; SCRATCH_LEN] = [0; SCRATCH_LEN];
    #[cfg(feature = "qemu")]
    static mut FLASH_STAND_IN: [u8; STAND_IN_LEN] = [0xFF; STAND_IN_LEN];
    finish(persist_run(Buffers {
        scratch: STORE_SCRATCH,
        #[cfg(feature = "qemu")]
        stand_in: FLASH_STAND_IN,
    }))
}

/// The persistence run: boot from the store, a baked-in snapshot or fresh; trials
/// with a save every [`SAVE_EVERY`]; a simulated reset halfway.
fn persist_run(buffers: Buffers) -> bool {
    let Some(mut core) = cortex_m::Peripherals::take() else {
        say!("error=core peripherals taken");
        return false;
    };
    measure::start(&mut core);
    say!("ssrl-firmware persistence run");
    let Some(learner) = learner_in_static() else {
        say!("error=learner init");
        return false;
    };
    let ok = run(buffers, learner, SELF_TEST_SEED);
    say!("result={}", if ok { "pass" } else { "fail" });
    ok
}

/// Trials between two saves: `SSRL_SAVE_EVERY` at build time, by default
/// `ssrl_store::endurance::DEFAULT_SAVE_PERIOD` (10). The store's endurance arithmetic
/// gives 6 erases of each 128 KiB sector per 4000-trial lifetime at 10 — 1,666
/// lifetimes within the F407's 10,000 erase cycles — while a power cut loses at most
/// 10 trials and the 2–4 s sector-erase stall comes every 350 trials.
pub const SAVE_EVERY: u32 = parse(env!("SSRL_SAVE_EVERY"));

/// A decimal `u32` at compile time (`build.rs` has checked it).
const fn parse(digits: &str) -> u32 {
    let bytes = digits.as_bytes();
    let mut value = 0u32;
    let mut i = 0;
    while i < bytes.len() {
        value = value * 10 + (bytes[i] - b'0') as u32;
        i += 1;
    }
    value
}

/// Trials of the QEMU run (a simulated reset halfway).
pub const TRIALS: u32 = self_test::SELF_TEST_TRIALS;

/// The largest snapshot of the paper's learner.
const SNAPSHOT_MAX: usize = snapshot::max_len::<19, 2, 800>();
/// The store's buffer: one frame of the largest snapshot.
pub const SCRATCH_LEN: usize = scratch_len(SNAPSHOT_MAX);
/// The QEMU build's RAM-backed flash: two 8 KiB sectors.
#[cfg(feature = "qemu")]
pub const STAND_IN_LEN: usize = 16 * 1024;

/// The statics the run needs, given by `main` (cortex-m-rt hands an `#[entry]`'s
/// `static mut`s over as `&'static mut`, once).
pub struct Buffers {
    /// The store's frame buffer.
    pub scratch: &'static mut [u8; SCRATCH_LEN],
    /// The RAM that stands in for flash in QEMU.
    #[cfg(feature = "qemu")]
    pub stand_in: &'static mut [u8; STAND_IN_LEN],
}

/// The snapshot baked into the image, if `SSRL_INITIAL_SNAPSHOT` named one at build time.
#[cfg(baked_snapshot)]
const BAKED: Option<&[u8]> = Some(include_bytes!(concat!(env!("OUT_DIR"), "/initial.ssrl")));
#[cfg(not(baked_snapshot))]
const BAKED: Option<&[u8]> = None;

type Store<'a, F> = SnapshotStore<'a, BlockingAsync<F>>;

/// Where the lifetime came from at boot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Boot {
    /// The store's latest snapshot.
    Flash,
    /// The snapshot baked into the image.
    Baked,
    /// A fresh learner.
    Fresh,
}

/// Instructions (QEMU) or cycles (silicon) of a span of SysTick/DWT ticks.
struct Costs {
    calibration: u32,
}

impl Costs {
    fn of(&self, ticks: u32) -> u64 {
        u64::from(ticks) * u64::from(measure::CALIBRATION_INSTRUCTIONS)
            / u64::from(self.calibration.max(1))
    }
}

/// The learner's boot: the store's snapshot, else the baked one, else fresh.
fn boot<F: NorFlash>(
    store: &mut Store<'_, F>,
    learner: &mut PaperLearner,
    seed: &mut u64,
    costs: &Costs,
) -> Boot {
    let begin = measure::now();
    let loaded = store.load_in_place();
    let found = measure::now();
    match loaded {
        Ok(Some(bytes)) => {
            match snapshot::restore::<19, 2, 800, DefaultRng>(learner, seed, bytes) {
                Ok(()) => {
                    let restored = measure::now();
                    say!(
                        "boot=flash trials={} bytes={} store_load_instructions={} restore_instructions={}",
                        learner.trials(),
                        bytes.len(),
                        costs.of(measure::elapsed(begin, found)),
                        costs.of(measure::elapsed(found, restored))
                    );
                    return Boot::Flash;
                }
                Err(e) => say!("boot_refused=flash reason={}", e.name()),
            }
        }
        Ok(None) => say!("boot_store=empty"),
        Err(_) => say!("boot_refused=flash reason=store_error"),
    }
    if let Some(bytes) = BAKED {
        match snapshot::restore::<19, 2, 800, DefaultRng>(learner, seed, bytes) {
            Ok(()) => {
                say!(
                    "boot=baked trials={} bytes={}",
                    learner.trials(),
                    bytes.len()
                );
                return Boot::Baked;
            }
            Err(e) => say!("boot_refused=baked reason={}", e.name()),
        }
    }
    *seed = SELF_TEST_SEED;
    if learner
        .restart(
            Config::PAPER,
            &mut DefaultRng::lifetime_start(SELF_TEST_SEED),
        )
        .is_err()
    {
        say!("error=paper config refused");
    }
    say!("boot=fresh seed={}", SELF_TEST_SEED);
    Boot::Fresh
}

/// Serialises the lifetime into the store's buffer and saves it; prints the costs.
fn save<F: NorFlash>(
    store: &mut Store<'_, F>,
    learner: &PaperLearner,
    seed: u64,
    costs: &Costs,
) -> bool {
    let begin = measure::now();
    let Ok(len) = snapshot::save::<19, 2, 800, DefaultRng>(learner, seed, store.blob_buffer())
    else {
        say!("error=snapshot does not fit the store's buffer");
        return false;
    };
    let encoded = measure::now();
    let saved = store.save_in_place(len);
    let done = measure::now();
    say!(
        "save trials={} bytes={} encode_instructions={} store_instructions={} ok={}",
        learner.trials(),
        len,
        costs.of(measure::elapsed(begin, encoded)),
        costs.of(measure::elapsed(encoded, done)),
        saved.is_ok()
    );
    saved.is_ok()
}

/// The persistence run over the QEMU build's RAM-backed flash: two 8 KiB sectors in
/// a `static`, byte programming (the F407's flash programs bytes too).
#[cfg(feature = "qemu")]
pub fn run(buffers: Buffers, learner: &'static mut PaperLearner, seed: u64) -> bool {
    let region = 0..STAND_IN_LEN as u32;
    match ssrl_store::ram::RamFlash::<'_, 1, { 8 * 1024 }>::new_erased(&mut buffers.stand_in[..]) {
        Ok(flash) => run_with(flash, region, buffers.scratch, learner, seed),
        Err(_) => {
            say!("error=ram flash");
            false
        }
    }
}

/// The persistence run over the STM32F407's own flash, sectors 10 and 11, through
/// stm32f4xx-hal's driver (hardware only: QEMU has no flash controller).
#[cfg(feature = "rtt")]
pub fn run(buffers: Buffers, learner: &'static mut PaperLearner, seed: u64) -> bool {
    use ssrl_store::stm32f407::STORE_REGION;
    let Some(peripherals) = stm32f4xx_hal::pac::Peripherals::take() else {
        say!("error=device peripherals taken");
        return false;
    };
    let flash = ssrl_store::stm32f4::Stm32f4Flash::new(peripherals.FLASH, STORE_REGION);
    run_with(flash, STORE_REGION, buffers.scratch, learner, seed)
}

/// The run over `flash`'s `region` (two sectors); true when every check holds.
fn run_with<F: NorFlash>(
    flash: F,
    region: Range<u32>,
    scratch: &'static mut [u8; SCRATCH_LEN],
    learner: &'static mut PaperLearner,
    mut seed: u64,
) -> bool {
    let costs = Costs {
        calibration: measure::calibrate(),
    };
    say!(
        "persist save_every={} trials={} snapshot_max={} baked={}",
        SAVE_EVERY,
        TRIALS,
        SNAPSHOT_MAX,
        BAKED.map_or(0, <[u8]>::len)
    );
    let Ok(mut store) = SnapshotStore::new_blocking(flash, region.clone(), &mut scratch[..]) else {
        say!("error=store config");
        return false;
    };
    let first = boot(&mut store, learner, &mut seed, &costs);
    let start = learner.trials();
    let mut ok = first != Boot::Flash;
    let mut world = ScriptedWorld::new();
    let mut reset_done = false;
    for _ in 0..TRIALS {
        if self_test::run(learner, seed, &mut world, 1, &mut ()).is_err() {
            say!("error=scripted run failed");
            return false;
        }
        if (learner.trials() - start) % SAVE_EVERY != 0 {
            continue;
        }
        ok &= save(&mut store, learner, seed, &costs);
        if !reset_done && learner.trials() - start >= TRIALS / 2 {
            // A simulated reset right after a save: the state in RAM is lost, the
            // flash keeps its bytes, and the boot must bring back what was saved.
            reset_done = true;
            let saved_at = learner.trials();
            *learner = PaperLearner::blank();
            seed = 0;
            let (flash, scratch) = store.into_parts();
            let Ok(reopened) =
                SnapshotStore::new_blocking(flash.into_inner(), region.clone(), scratch)
            else {
                say!("error=store config");
                return false;
            };
            store = reopened;
            let again = boot(&mut store, learner, &mut seed, &costs);
            ok &= again == Boot::Flash && learner.trials() == saved_at;
        }
    }
    ok &= reset_done;
    say!(
        "persist_done trials={} from={} digest={}",
        learner.trials(),
        start,
        self_test::digest(learner)
    );
    let digest_ok = learner.trials() == start + TRIALS;
    ok &= full_window_costs(&mut store, learner, &mut seed, &costs);
    say!(
        "budget persist_store_bytes={} persist_scratch_bytes={}",
        core::mem::size_of::<Store<'_, F>>(),
        SCRATCH_LEN
    );
    ok && digest_ok
}

/// The costs of the largest snapshot: the window filled (800 more trials' rewards, no
/// steps, so μ and σ stay), then an encode, a save, a load and a restore.
fn full_window_costs<F: NorFlash>(
    store: &mut Store<'_, F>,
    learner: &mut PaperLearner,
    seed: &mut u64,
    costs: &Costs,
) -> bool {
    for _ in 0..learner.window().len() {
        if learner.end_trial(0.25).is_err() {
            return false;
        }
    }
    let begin = measure::now();
    let Ok(len) = snapshot::save::<19, 2, 800, DefaultRng>(learner, *seed, store.blob_buffer())
    else {
        return false;
    };
    let encoded = measure::now();
    let saved = store.save_in_place(len).is_ok();
    let stored = measure::now();
    let found = store.load_in_place().ok().flatten().map(<[u8]>::len) == Some(len);
    let loaded = measure::now();
    let restored = match store.load_in_place() {
        Ok(Some(bytes)) => {
            // The restore and the next trial's generator, derived from the seed: all a
            // lifetime needs to go on.
            let at = measure::now();
            let ok = snapshot::restore::<19, 2, 800, DefaultRng>(learner, seed, bytes).is_ok();
            core::hint::black_box(DefaultRng::for_trial(*seed, learner.trials()));
            (ok, measure::elapsed(at, measure::now()))
        }
        _ => (false, 0),
    };
    say!(
        "full_snapshot bytes={} encode_instructions={} store_save_instructions={} store_load_instructions={} restore_instructions={}",
        len,
        costs.of(measure::elapsed(begin, encoded)),
        costs.of(measure::elapsed(encoded, stored)),
        costs.of(measure::elapsed(stored, loaded)),
        costs.of(restored.1)
    );
    saved && found && restored.0
}
