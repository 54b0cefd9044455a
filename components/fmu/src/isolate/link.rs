//! The exchange area's layout and the handshake between the parent and a host.
//!
//! One request at a time: the parent writes the operands, then increments the
//! request word `REQ` (release) and wakes the host if it sleeps; the host
//! answers, stores the sequence number into `RESP` (release) and wakes the
//! parent if it sleeps. A waiter first spins for the budget of its [`Spin`]
//! (bounded, adapted to how long the waits turn out to be), then sets its sleep
//! flag, re-reads the word and sleeps on it with `futex`; the waker wakes only
//! when it finds the flag set (`SeqCst` on both: either the waiter sees the new
//! word or the waker sees the flag), so an exchange between two running sides
//! makes no system call. The parent sleeps in slices of [`SLICE`] and looks at
//! the host between them (`waitpid`), so a dead host is seen within one slice
//! and a call longer than the timeout is stopped.
#![forbid(unsafe_code)]

use super::os::Shared;
use rustix::thread::futex;
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

/// Atomic words (indices into [`Shared::word`]).
pub mod w {
    /// Request sequence number (parent writes).
    pub const REQ: usize = 0;
    /// The host sleeps on `REQ`.
    pub const REQ_SLEEP: usize = 1;
    /// Sequence number of the last answered request (host writes).
    pub const RESP: usize = 2;
    /// The parent sleeps on `RESP`.
    pub const RESP_SLEEP: usize = 3;
    /// The operation ([`super::Op`]).
    pub const OP: usize = 4;
    /// The answer: 0 done, 1 error with text, 2 wrong snapshot length.
    pub const STATUS: usize = 5;
    /// Number of `f64`s (or bytes of an encoded message) in the data area.
    pub const N: usize = 6;
    /// Length of the name of the FMI function being called (in the host).
    pub const CALL_LEN: usize = 7;
    /// Bytes of log records in the log area.
    pub const LOG_LEN: usize = 8;
    /// Log records that did not fit in the log area.
    pub const LOG_DROPPED: usize = 9;
    /// Bytes of text in the text area.
    pub const TEXT_LEN: usize = 10;
    /// Status 2: expected and given snapshot lengths.
    pub const EXPECTED: usize = 11;
    /// See [`EXPECTED`].
    pub const GOT: usize = 12;
    /// The instance of the host a request is for (the index its open returned).
    pub const INST: usize = 13;
    /// The entry of a batch ([`super::Op::Steps`]) the host is at (0 for other calls):
    /// who was in flight when it died, whose timeout runs.
    pub const CUR: usize = 14;
}

/// Values of [`w::STATUS`].
pub mod status {
    /// Done.
    pub const OK: u32 = 0;
    /// An error; its message is the text.
    pub const ERROR: u32 = 1;
    /// A snapshot of the wrong length ([`super::w::EXPECTED`], [`super::w::GOT`]).
    pub const BAD_STATE: u32 = 2;
    /// Open refused: the FMU may be instantiated only once per process and an
    /// instance of it lives in this host (the text says which).
    pub const ONLY_ONCE: u32 = 3;
    /// The block ended the simulation ([`torsion_core::BlockError::Terminated`]): the time
    /// reached is at [`super::T`], the reason is the text.
    pub const TERMINATED: u32 = 4;
}

/// Byte offset of the time `t` (f64).
pub const T: usize = 64;
/// Byte offset of the FMI function name.
pub const CALL: usize = 80;
/// Room for the FMI function name.
pub const CALL_CAP: usize = 128;
/// Byte offset of the log records.
pub const LOG: usize = 4096;
/// Room for the log records of one call.
pub const LOG_CAP: usize = 256 << 10;
/// Byte offset of the text (an error message).
pub const TEXT: usize = LOG + LOG_CAP;
/// Room for the text.
pub const TEXT_CAP: usize = 64 << 10;
/// Byte offset of the data: the value vector, a snapshot, an encoded message.
pub const DATA: usize = TEXT + TEXT_CAP;
/// Room for the data (pages are only allocated when written).
pub const DATA_CAP: usize = 64 << 20;
/// Length of the whole area.
pub const AREA: usize = DATA + DATA_CAP;

/// How long the parent sleeps at most before it looks at the host again.
pub const SLICE: Duration = Duration::from_millis(20);

/// Longest spin of the parent waiting for an answer (an FMI call of a small FMU
/// takes about a microsecond; a host that has not answered by then is busy or not
/// running, and the parent sleeps).
pub const PARENT_SPIN: Duration = Duration::from_micros(20);
/// Longest spin of a host waiting for the next request after an answer (the
/// parent's work between two calls of a step is the master's few copies and the
/// native blocks).
pub const HOST_SPIN: Duration = Duration::from_micros(50);
/// Environment variable: the longest spin of either side in µs instead of [`PARENT_SPIN`]
/// and [`HOST_SPIN`], whatever the run queue (`0`: sleep at once), read when a host starts
/// (by both processes).
pub const SPIN_ENV: &str = "TORSION_FMU_SPIN_US";
/// A side whose budget has fallen to zero tries a full spin again after this many waits.
const PROBE_EVERY: u32 = 64;

/// Waits between two looks at the machine's run queue ([`room_to_spin`]).
const LOOK_EVERY: u32 = 1024;

/// The spin budget of one waiting side: a wait that ended within the longest spin
/// sets it to that spin, a longer one halves it (a partner that is descheduled or
/// busy is waited for asleep, not with a spinning CPU, on a shared machine); at
/// zero, one wait in [`PROBE_EVERY`] spins again. There is no spinning while the
/// machine has more runnable threads than CPUs ([`room_to_spin`], looked at every
/// [`LOOK_EVERY`] waits): a spinning side then takes the CPU its partner needs.
/// With one CPU it stays zero.
pub struct Spin {
    max_ns: u64,
    budget_ns: u64,
    idle_waits: u32,
    cpus: usize,
    /// Set by [`SPIN_ENV`]: spin whatever the run queue.
    forced: bool,
    room: bool,
    waits: u32,
}

/// Whether the machine has a CPU for each runnable thread (the count of runnable threads
/// of `/proc/loadavg`, which includes the one reading it, at most `cpus`).
fn room_to_spin(cpus: usize) -> bool {
    let Ok(s) = std::fs::read_to_string("/proc/loadavg") else { return true };
    let running = s.split_whitespace().nth(3).and_then(|f| f.split_once('/')).and_then(|(r, _)| r.parse().ok());
    running.is_none_or(|r: usize| r <= cpus)
}

impl Spin {
    fn new(max: Duration) -> Spin {
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        let forced = std::env::var(SPIN_ENV).ok().and_then(|s| s.parse::<f64>().ok()).filter(|f| *f >= 0.0);
        let max_ns = match forced {
            Some(f) => (f.min(1e6) * 1e3) as u64,
            None if cpus > 1 => max.as_nanos() as u64,
            None => 0,
        };
        let room = max_ns > 0 && (forced.is_some() || room_to_spin(cpus));
        Spin { max_ns, budget_ns: max_ns, idle_waits: 0, cpus, forced: forced.is_some(), room, waits: 0 }
    }

    /// The parent's spin ([`PARENT_SPIN`]).
    pub fn parent() -> Spin {
        Spin::new(PARENT_SPIN)
    }

    /// A host's spin ([`HOST_SPIN`]).
    pub fn host() -> Spin {
        Spin::new(HOST_SPIN)
    }

    /// Spin until `wd == value` or the budget is spent; `true` if it came.
    fn spin(&mut self, wd: &AtomicU32, value: u32, start: Instant) -> bool {
        if self.max_ns == 0 {
            return false;
        }
        self.waits += 1;
        if self.waits >= LOOK_EVERY && !self.forced {
            self.waits = 0;
            self.room = room_to_spin(self.cpus);
        }
        if !self.room {
            return false;
        }
        let mut budget = self.budget_ns;
        if budget == 0 {
            self.idle_waits += 1;
            if self.idle_waits >= PROBE_EVERY {
                self.idle_waits = 0;
                budget = self.max_ns;
            }
        }
        if budget == 0 {
            return false;
        }
        loop {
            for _ in 0..32 {
                if wd.load(Ordering::Acquire) == value {
                    self.budget_ns = self.max_ns;
                    return true;
                }
                std::hint::spin_loop();
            }
            if start.elapsed().as_nanos() as u64 > budget {
                return false;
            }
        }
    }

    /// After a wait that slept: keep spinning if the wait was short, else spin less.
    fn slept(&mut self, waited: Duration) {
        if (waited.as_nanos() as u64) <= self.max_ns {
            self.budget_ns = self.max_ns;
        } else {
            self.budget_ns /= 2;
            if self.budget_ns < 500 {
                self.budget_ns = 0;
            }
        }
    }
}

/// Publish a new value of word `word` and wake the other side if it sleeps on it.
pub fn publish(a: &Shared, word: usize, sleep: usize, value: u32) {
    a.word(word).store(value, Ordering::SeqCst);
    if a.word(sleep).swap(0, Ordering::SeqCst) == 1 {
        let _ = futex::wake(a.word(word), futex::Flags::empty(), i32::MAX as u32);
    }
}

/// Wait until word `word` equals `value`: spin for the budget of `spin`, then sleep
/// on it for at most `slice` at a time, calling `between` after each sleep (`Err`
/// ends the wait).
pub fn wait_for<E>(
    a: &Shared,
    word: usize,
    sleep: usize,
    value: u32,
    spin: &mut Spin,
    slice: Option<Duration>,
    mut between: impl FnMut() -> Result<(), E>,
) -> Result<(), E> {
    let wd: &AtomicU32 = a.word(word);
    let start = Instant::now();
    if spin.spin(wd, value, start) {
        return Ok(());
    }
    let ts = slice.map(|s| futex::Timespec { tv_sec: s.as_secs() as _, tv_nsec: s.subsec_nanos() as _ });
    loop {
        a.word(sleep).store(1, Ordering::SeqCst);
        let cur = wd.load(Ordering::SeqCst);
        if cur == value {
            a.word(sleep).store(0, Ordering::SeqCst);
            spin.slept(start.elapsed());
            return Ok(());
        }
        let _ = futex::wait(wd, futex::Flags::empty(), cur, ts.as_ref());
        if wd.load(Ordering::Acquire) == value {
            spin.slept(start.elapsed());
            return Ok(());
        }
        between()?;
    }
}

/// Write `text` into the text area at byte `at` (truncated to the room left, at a character
/// boundary); returns its length there. The texts of a batch follow each other.
pub fn put_text_at(a: &Shared, at: usize, text: &str) -> usize {
    let mut n = text.len().min(TEXT_CAP.saturating_sub(at));
    while !text.is_char_boundary(n) {
        n -= 1;
    }
    a.write(TEXT + at, &text.as_bytes()[..n]);
    n
}

/// The text of `len` bytes at byte `at` of the text area ([`put_text_at`]).
pub fn text_at(a: &Shared, at: usize, len: usize) -> String {
    let end = (at + len).min(TEXT_CAP);
    let mut b = vec![0u8; end.saturating_sub(at)];
    a.read(TEXT + at.min(TEXT_CAP), &mut b);
    String::from_utf8_lossy(&b).into_owned()
}

/// Batch entries ([`super::Op::Steps`]) in the data area: a count, then per entry a header
/// of [`ENTRY_HEAD`] `f64`s and the value vector. The parent writes the header's slot,
/// `t`, `h` and `n` and the values; the host overwrites the values and writes the status,
/// its two operands and the length of its text (in the text area, one after the other).
pub mod entry {
    /// The host instance.
    pub const SLOT: usize = 0;
    /// Communication point.
    pub const T: usize = 1;
    /// Step.
    pub const H: usize = 2;
    /// Number of values.
    pub const N: usize = 3;
    /// [`super::status`] of the step.
    pub const STATUS: usize = 4;
    /// Status TERMINATED: the time reached.
    pub const AUX: usize = 5;
    /// Bytes of the entry's text.
    pub const TEXT_LEN: usize = 6;
}
/// `f64`s of an entry's header (see [`entry`]).
pub const ENTRY_HEAD: usize = 8;

/// Write a text (truncated to the room there is, at a character boundary).
pub fn put_text(a: &Shared, text: &str) {
    let mut n = text.len().min(TEXT_CAP);
    while !text.is_char_boundary(n) {
        n -= 1;
    }
    a.write(TEXT, &text.as_bytes()[..n]);
    a.word(w::TEXT_LEN).store(n as u32, Ordering::Relaxed);
}

/// The text written by [`put_text`].
pub fn text(a: &Shared) -> String {
    let n = (a.word(w::TEXT_LEN).load(Ordering::Relaxed) as usize).min(TEXT_CAP);
    let mut b = vec![0u8; n];
    a.read(TEXT, &mut b);
    String::from_utf8_lossy(&b).into_owned()
}

/// Write an encoded message into the data area.
pub fn put_bytes(a: &Shared, b: &[u8]) -> Result<(), String> {
    if b.len() > DATA_CAP {
        return Err(format!("a message of {} bytes does not fit the exchange area ({DATA_CAP} bytes)", b.len()));
    }
    a.write(DATA, b);
    a.word(w::N).store(b.len() as u32, Ordering::Relaxed);
    Ok(())
}

/// The message written by [`put_bytes`].
pub fn bytes(a: &Shared) -> Vec<u8> {
    let n = (a.word(w::N).load(Ordering::Relaxed) as usize).min(DATA_CAP);
    let mut b = vec![0u8; n];
    a.read(DATA, &mut b);
    b
}

/// Write `f64`s into the data area.
pub fn put_f64s(a: &Shared, v: &[f64]) -> Result<(), String> {
    if v.len() * 8 > DATA_CAP {
        return Err(format!("{} values do not fit the exchange area ({DATA_CAP} bytes)", v.len()));
    }
    a.write_f64s(DATA, v);
    a.word(w::N).store(v.len() as u32, Ordering::Relaxed);
    Ok(())
}

/// The number of `f64`s in the data area.
pub fn n(a: &Shared) -> usize {
    (a.word(w::N).load(Ordering::Relaxed) as usize).min(DATA_CAP / 8)
}

/// The FMI function the host is in (or was in when it died).
pub fn call_name(a: &Shared) -> String {
    let n = (a.word(w::CALL_LEN).load(Ordering::Relaxed) as usize).min(CALL_CAP);
    let mut b = vec![0u8; n];
    a.read(CALL, &mut b);
    String::from_utf8_lossy(&b).into_owned()
}

/// Record the FMI function the host is about to call.
pub fn set_call_name(a: &Shared, name: &str) {
    let n = name.len().min(CALL_CAP);
    a.write(CALL, &name.as_bytes()[..n]);
    a.word(w::CALL_LEN).store(n as u32, Ordering::Relaxed);
}

/// Append one log record of host instance `slot` (`level`: 0 info, 1 warning, 2 error);
/// counted as dropped when the log area is full.
pub fn push_log(a: &Shared, slot: u32, level: u8, category: &str, message: &str) {
    let len = a.word(w::LOG_LEN).load(Ordering::Relaxed) as usize;
    let (c, m) = (category.as_bytes(), message.as_bytes());
    let need = 13 + c.len() + m.len();
    if len + need > LOG_CAP {
        a.word(w::LOG_DROPPED).fetch_add(1, Ordering::Relaxed);
        return;
    }
    let mut rec = Vec::with_capacity(need);
    rec.extend_from_slice(&slot.to_le_bytes());
    rec.push(level);
    rec.extend_from_slice(&(c.len() as u32).to_le_bytes());
    rec.extend_from_slice(&(m.len() as u32).to_le_bytes());
    rec.extend_from_slice(c);
    rec.extend_from_slice(m);
    a.write(LOG + len, &rec);
    a.word(w::LOG_LEN).store((len + need) as u32, Ordering::Relaxed);
}

/// One log record of the host: the instance's slot, level, category, message.
pub type Record = (u32, u8, String, String);

/// Take the log records and the count of dropped ones, leaving the log area empty.
pub fn take_log(a: &Shared) -> (Vec<Record>, u32) {
    let len = (a.word(w::LOG_LEN).load(Ordering::Relaxed) as usize).min(LOG_CAP);
    let dropped = a.word(w::LOG_DROPPED).swap(0, Ordering::Relaxed);
    if len == 0 {
        return (Vec::new(), dropped);
    }
    let mut b = vec![0u8; len];
    a.read(LOG, &mut b);
    a.word(w::LOG_LEN).store(0, Ordering::Relaxed);
    let mut out = Vec::new();
    let mut i = 0;
    let u32_at = |b: &[u8], i: usize| b.get(i..i + 4).map(|s| u32::from_le_bytes([s[0], s[1], s[2], s[3]]) as usize);
    while i + 13 <= b.len() {
        let (Some(slot), Some(cl), Some(ml)) = (u32_at(&b, i), u32_at(&b, i + 5), u32_at(&b, i + 9)) else { break };
        let (cs, ms) = (i + 13, i + 13 + cl);
        let Some(end) = ms.checked_add(ml).filter(|&e| e <= b.len()) else { break };
        let s = |r: std::ops::Range<usize>| String::from_utf8_lossy(&b[r]).into_owned();
        out.push((slot as u32, b[i + 4], s(cs..ms), s(ms..end)));
        i = end;
    }
    (out, dropped)
}
