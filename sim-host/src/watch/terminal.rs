//! The terminal side of the live view: raw mode and the alternate screen while it
//! shows, restored on every way out (the end of the run, `q`, Ctrl-C, an error, a
//! panic on any thread, a second SIGTERM), and the loop that redraws and reads keys.
//!
//! The run works on a thread of its own; this thread (the main one) owns the
//! terminal. Keys: `q` or Ctrl-C while the run works asks it to stop, through the same
//! flag as SIGINT ([`ssrl_lab::interrupt`]): it ends with status 130 and writes
//! nothing. In raw mode Ctrl-C is a key, not a signal; a SIGINT or SIGTERM sent from
//! elsewhere still goes through the signal handler. Once the run has finished and
//! written its results, the view stays until `q` (or Ctrl-C, or Esc) closes it; the
//! status is then the run's, 0.

use std::io::{self, Stdout, stdout};
use std::sync::Once;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use ratatui::Terminal;
use ratatui::backend::CrosstermBackend;
use ratatui::crossterm::event::{self, Event, KeyCode, KeyEvent, KeyEventKind, KeyModifiers};
use ratatui::crossterm::{cursor, execute, terminal};
use ssrl_lab::interrupt;

use super::Watcher;
use super::draw::draw;
use super::model::RunState;

/// How long the loop waits for a key between frames: about five frames a second,
/// enough to see learning happen, little of a core spent drawing.
const FRAME: Duration = Duration::from_millis(200);

/// Whether the terminal is in raw mode on the alternate screen (set once entered,
/// cleared by [`leave`]).
static SHOWING: AtomicBool = AtomicBool::new(false);

/// Leaves raw mode and the alternate screen and shows the cursor, once however many
/// ways out call it. Safe to call when the view never started.
pub(crate) fn leave() {
    if SHOWING.swap(false, Ordering::SeqCst) {
        // Raw mode first: it changes more than the screen does.
        let _ = terminal::disable_raw_mode();
        let _ = execute!(stdout(), terminal::LeaveAlternateScreen, cursor::Show);
    }
}

/// The terminal while the view shows; dropping it (returns, errors, unwinding)
/// restores the terminal.
pub(crate) struct Screen {
    terminal: Terminal<CrosstermBackend<Stdout>>,
}

impl Drop for Screen {
    fn drop(&mut self) {
        leave();
    }
}

/// Takes the terminal: raw mode, the alternate screen, the cursor hidden.
pub(crate) fn enter() -> io::Result<Screen> {
    static HOOK: Once = Once::new();
    // A panic on any thread (a worker's too) restores the terminal before its message
    // is printed, so that the message is readable, and stops the rest of the run: the
    // panic ends it anyway (rayon hands it on once the lifetimes under way are done).
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            interrupt::request();
            leave();
            previous(info);
        }));
    });
    terminal::enable_raw_mode()?;
    SHOWING.store(true, Ordering::SeqCst);
    let entered = execute!(stdout(), terminal::EnterAlternateScreen, cursor::Hide)
        .and_then(|()| Terminal::new(CrosstermBackend::new(stdout())));
    match entered {
        Ok(terminal) => Ok(Screen { terminal }),
        Err(e) => {
            leave();
            Err(e)
        }
    }
}

/// Whether `key` closes the view or stops the run: `q`, Ctrl-C, and Esc once the run
/// has finished.
fn is_stop(key: &KeyEvent, finished: bool) -> bool {
    if key.kind != KeyEventKind::Press {
        return false;
    }
    match key.code {
        KeyCode::Char('q' | 'Q') => true,
        KeyCode::Char('c') => key.modifiers.contains(KeyModifiers::CONTROL),
        KeyCode::Esc => finished,
        _ => false,
    }
}

/// Draws a frame, then waits up to [`FRAME`] for a key; true when a stop key came.
fn frame(screen: &mut Screen, watcher: &Watcher, finished: bool) -> io::Result<bool> {
    screen.terminal.draw(|f| draw(f, &watcher.model()))?;
    if event::poll(FRAME)?
        && let Event::Key(key) = event::read()?
    {
        return Ok(is_stop(&key, finished));
    }
    Ok(false)
}

/// Runs `work` on its own thread while `screen` shows it, and returns what it
/// returned. A terminal that cannot be drawn on stops the run (as `q` would) and is
/// said on stderr once the view is gone.
pub(crate) fn show<T: Send, E: Send>(
    mut screen: Screen,
    watcher: &Watcher,
    work: impl FnOnce() -> Result<T, E> + Send,
) -> Result<T, E> {
    let mut failed = None;
    let result = std::thread::scope(|scope| {
        let running = scope.spawn(work);
        while !running.is_finished() && SHOWING.load(Ordering::SeqCst) {
            match frame(&mut screen, watcher, false) {
                Ok(true) => {
                    interrupt::request();
                    watcher.model().state = RunState::Stopping;
                }
                Ok(false) => {}
                Err(e) => {
                    failed = Some(e);
                    interrupt::request();
                    break;
                }
            }
        }
        match running.join() {
            Ok(result) => result,
            Err(panic) => std::panic::resume_unwind(panic),
        }
    });
    if result.is_ok() && !interrupt::requested() && failed.is_none() {
        watcher.model().state = RunState::Finished;
        while SHOWING.load(Ordering::SeqCst) {
            match frame(&mut screen, watcher, true) {
                Ok(false) => {}
                Ok(true) => break,
                Err(e) => {
                    failed = Some(e);
                    break;
                }
            }
        }
    }
    drop(screen);
    if let Some(e) = failed {
        eprintln!(
            "error: the live view could not draw ({e}); a run still working then was stopped"
        );
    }
    result
}
