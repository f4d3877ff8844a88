//! One writer per output folder: a run, a resume, a study or an export holds its folder
//! with a lock file, `.slosh.lock`, locked with `flock` before anything else is written
//! there. The kernel releases the lock however the process ends (a crash and `kill -9`
//! included), so the lock of a dead process is recognised as stale and taken over; the
//! file names its holder (process, command, start), which a refused second writer quotes.
//! Within one process the lock is re-entrant: a study that holds its folder may run into
//! it.

use std::collections::HashMap;
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, Write};
use std::os::unix::fs::MetadataExt;
use std::os::unix::io::AsRawFd;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use anyhow::{bail, Context, Result};

/// The lock file's name inside the folder it holds.
pub const LOCK_FILE: &str = ".slosh.lock";

/// The folders this process holds: how many holders each has, its lock file, and whether
/// the first hold created the folder (then an empty folder is removed with the last).
static HELD: Mutex<Option<HashMap<PathBuf, Held>>> = Mutex::new(None);

struct Held {
    holders: usize,
    _file: File,
    created: bool,
}

/// The hold of one folder; dropped, it releases the folder (the last holder in this
/// process removes the lock file).
#[derive(Debug)]
pub struct FolderLock {
    key: PathBuf,
}

/// Takes `dir` (created if needed) for this process, or refuses at once, naming the
/// process that holds it.
pub fn hold(dir: &Path) -> Result<FolderLock> {
    if dir.exists() && !dir.is_dir() {
        bail!("the output folder `{}` is a file", dir.display());
    }
    let created = !dir.exists();
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create output folder `{}`", dir.display()))?;
    let key = std::fs::canonicalize(dir).with_context(|| format!("cannot resolve `{}`", dir.display()))?;
    let mut held = HELD.lock().unwrap_or_else(|e| e.into_inner());
    let map = held.get_or_insert_with(HashMap::new);
    if let Some(h) = map.get_mut(&key) {
        h.holders += 1;
        return Ok(FolderLock { key });
    }
    let file = take(&key.join(LOCK_FILE))?;
    map.insert(key.clone(), Held { holders: 1, _file: file, created });
    Ok(FolderLock { key })
}

/// Opens and locks the lock file at `path`, writes this process into it.
fn take(path: &Path) -> Result<File> {
    loop {
        let mut f = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(path)
            .with_context(|| format!("cannot open the lock file `{}`", path.display()))?;
        // SAFETY: flock on a file descriptor this function owns; no memory is shared.
        let r = unsafe { libc::flock(f.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
        let mut before = String::new();
        let _ = f.read_to_string(&mut before);
        if r != 0 {
            let err = std::io::Error::last_os_error();
            if err.raw_os_error() == Some(libc::EWOULDBLOCK) {
                let holder = before.trim();
                let holder = if holder.is_empty() { "a process that has not yet said which".to_string() } else { holder.to_string() };
                bail!(
                    "the output folder `{}` is held by another slosh: {holder}; wait for it to end or choose another folder",
                    path.parent().unwrap_or(path).display()
                );
            }
            return Err(err).with_context(|| format!("cannot lock `{}`", path.display()));
        }
        // The file may have been removed by its last holder between our open and our
        // lock: then the lock is on a file no one else sees; open again.
        let same = match (f.metadata(), std::fs::metadata(path)) {
            (Ok(a), Ok(b)) => a.ino() == b.ino() && a.dev() == b.dev(),
            _ => false,
        };
        if !same {
            continue;
        }
        if !before.trim().is_empty() {
            crate::eprintln!("note: `{}` was held by a process that has ended ({}): taken over", path.display(), before.trim());
        }
        let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
        let cmd: Vec<String> = std::env::args().collect();
        let me = format!("process {} (`{}`), since {}", std::process::id(), cmd.join(" "), utc(now));
        f.set_len(0)?;
        f.rewind()?;
        f.write_all(me.as_bytes())?;
        f.flush()?;
        return Ok(f);
    }
}

/// Seconds since the Unix epoch as `YYYY-MM-DD hh:mm:ss UTC` (days to a civil date:
/// H. Hinnant's algorithm).
fn utc(secs: u64) -> String {
    let (days, rem) = ((secs / 86400) as i64, secs % 86400);
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02} UTC", rem / 3600, rem % 3600 / 60, rem % 60)
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        let mut held = HELD.lock().unwrap_or_else(|e| e.into_inner());
        let Some(map) = held.as_mut() else { return };
        let last = match map.get_mut(&self.key) {
            Some(h) => {
                h.holders -= 1;
                h.holders == 0
            }
            None => false,
        };
        if last {
            if let Some(h) = map.remove(&self.key) {
                let created = h.created;
                // Removed while still locked, then closed (which unlocks); a folder this
                // hold created and nothing was written into goes too.
                let _ = std::fs::remove_file(self.key.join(LOCK_FILE));
                drop(h);
                if created {
                    let _ = std::fs::remove_dir(&self.key);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_read_as_utc() {
        assert_eq!(utc(0), "1970-01-01 00:00:00 UTC");
        assert_eq!(utc(951_782_400 + 3661), "2000-02-29 01:01:01 UTC");
    }

    #[test]
    fn a_folder_is_held_reentrantly_and_released() {
        let d = tempfile::tempdir().unwrap();
        let a = hold(d.path()).unwrap();
        let b = hold(d.path()).unwrap();
        assert!(d.path().join(LOCK_FILE).is_file());
        // Another open file description (as another process has) is refused.
        let f = File::open(d.path().join(LOCK_FILE)).unwrap();
        // SAFETY: flock on a descriptor owned here.
        assert_ne!(unsafe { libc::flock(f.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) }, 0);
        drop(a);
        assert!(d.path().join(LOCK_FILE).is_file());
        drop(b);
        assert!(!d.path().join(LOCK_FILE).exists());
    }
}
