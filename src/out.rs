//! Printing that survives a closed stdout or stderr. `println!` and friends panic when
//! the other end of a pipe has gone (`slosh run CASE | head -2`: "failed printing to
//! stdout: Broken pipe", exit 101); the crate's own [`println!`](crate::println),
//! [`print!`](crate::print), [`eprintln!`](crate::eprintln) and [`eprint!`](crate::eprint)
//! shadow them and drop what cannot be written, so the program goes on and finishes its
//! files, and exits as it would have.

use std::fmt::Arguments;
use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};

static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);

/// Writes to stdout; a write that fails (a closed pipe) is dropped, and so is every
/// later one.
pub fn stdout(args: Arguments) {
    if STDOUT_CLOSED.load(Ordering::Relaxed) {
        return;
    }
    let mut o = std::io::stdout().lock();
    if o.write_fmt(args).and_then(|()| o.flush()).is_err() {
        STDOUT_CLOSED.store(true, Ordering::Relaxed);
    }
}

/// Writes to stderr; a write that fails is dropped.
pub fn stderr(args: Arguments) {
    let _ = std::io::stderr().lock().write_fmt(args);
}

/// Whether a write to stdout has failed (its reader has gone).
pub fn stdout_closed() -> bool {
    STDOUT_CLOSED.load(Ordering::Relaxed)
}
