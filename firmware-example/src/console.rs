//! What a binary prints and how it ends: semihosting and QEMU's exit status (feature
//! `qemu`), or defmt over RTT and a breakpoint on silicon (feature `rtt`).

#[cfg(feature = "rtt")]
use defmt_rtt as _;
// The hardware build links the STM32F407's device crate: its interrupt vectors, and
// the flash driver the `persist` build stores snapshots with.
#[cfg(feature = "rtt")]
use stm32f4xx_hal as _;

/// Prints one line: semihosting in QEMU, defmt on silicon. Arguments are integers
/// and `&str` only: float formatting would cost kilobytes of flash.
#[macro_export]
macro_rules! say {
    ($($arg:tt)*) => {{
        #[cfg(feature = "qemu")]
        cortex_m_semihosting::hprintln!($($arg)*);
        #[cfg(feature = "rtt")]
        defmt::println!($($arg)*);
    }};
}

/// A panic fails the run: in QEMU it prints where it happened and exits 1; on silicon
/// it executes `udf`, and probe-rs reports the fault with a backtrace (file and line
/// from the ELF's debug info) and exits non-zero. The message is deliberately not
/// formatted: formatting it (as `panic-semihosting` and `panic-probe`'s `print-defmt`
/// do) links every panic message's formatting code, and one of them — `f32::clamp`'s
/// bounds assert in `Learner::end_trial` — pulls in core's float formatting, ~23 KiB
/// of flash. (On silicon not even the location is logged: defmt-rtt's logger can
/// itself panic, which would keep the message formatting alive.)
#[panic_handler]
fn panic(info: &core::panic::PanicInfo<'_>) -> ! {
    #[cfg(feature = "rtt")]
    {
        let _ = info;
        cortex_m::asm::udf()
    }
    #[cfg(not(feature = "rtt"))]
    {
        match info.location() {
            Some(at) => say!("panicked at {}:{}:{}", at.file(), at.line(), at.column()),
            None => say!("panicked"),
        }
        finish(false)
    }
}

/// Ends the run: QEMU exits with status 0 when `ok`, else 1.
#[cfg(feature = "qemu")]
pub fn finish(ok: bool) -> ! {
    use cortex_m_semihosting::debug;
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    loop {
        cortex_m::asm::wfi();
    }
}

/// Ends the run: probe-rs stops at the breakpoint; the log's last line says how it went.
#[cfg(feature = "rtt")]
pub fn finish(ok: bool) -> ! {
    let _ = ok;
    loop {
        cortex_m::asm::bkpt();
    }
}
