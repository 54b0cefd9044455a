//! A small log for messages that blocks report while they run (an imported
//! FMU's logger callback is the first user): records with the instance name,
//! a category, a level and the text, collected by a [`LogSink`].
//!
//! Nothing here prints. A master or a script runner gives its instances a sink
//! (a [`MemoryLog`] it reads after the run, or its own [`LogSink`]); blocks made
//! without one write to [`global`], a bounded process-wide [`MemoryLog`] that
//! keeps the newest [`GLOBAL_CAPACITY`] records.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex, OnceLock};

/// Severity of a log record (FMI status of the logger call).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Level {
    /// Information (FMI status OK or Pending).
    Info,
    /// Warning (FMI status Warning).
    Warning,
    /// Error (FMI status Discard, Error, Fatal or one outside the enumeration).
    Error,
}

/// One message: which instance said it, under which category, how severe.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogRecord {
    /// Name of the instance that logged it.
    pub instance: String,
    /// Log category, e.g. the category of an FMU's logger call.
    pub category: String,
    /// Severity.
    pub level: Level,
    /// The message text.
    pub message: String,
}

impl std::fmt::Display for LogRecord {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "[{:?}] {} ({}): {}", self.level, self.instance, self.category, self.message)
    }
}

/// Where log records go. Called from whichever thread the block runs on.
pub trait LogSink: Send + Sync {
    /// Take one record.
    fn record(&self, r: LogRecord);
}

/// A sink that keeps records in memory, optionally only the newest `capacity`
/// (older ones are dropped and counted). Clones share the same buffer.
#[derive(Debug, Clone)]
pub struct MemoryLog {
    inner: Arc<Mutex<Buf>>,
}

#[derive(Debug)]
struct Buf {
    records: VecDeque<LogRecord>,
    capacity: usize,
    dropped: u64,
}

impl Default for MemoryLog {
    fn default() -> Self {
        Self::bounded(usize::MAX)
    }
}

impl MemoryLog {
    /// An unbounded log.
    pub fn new() -> Self {
        Self::default()
    }
    /// A log that keeps only the newest `capacity` records.
    pub fn bounded(capacity: usize) -> Self {
        MemoryLog { inner: Arc::new(Mutex::new(Buf { records: VecDeque::new(), capacity, dropped: 0 })) }
    }
    fn buf(&self) -> std::sync::MutexGuard<'_, Buf> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }
    /// A copy of the records kept, oldest first.
    pub fn records(&self) -> Vec<LogRecord> {
        self.buf().records.iter().cloned().collect()
    }
    /// The records kept, oldest first, leaving the log empty.
    pub fn take(&self) -> Vec<LogRecord> {
        self.buf().records.drain(..).collect()
    }
    /// Records dropped because the log was full.
    pub fn dropped(&self) -> u64 {
        self.buf().dropped
    }
}

impl LogSink for MemoryLog {
    fn record(&self, r: LogRecord) {
        let mut b = self.buf();
        if b.capacity == 0 {
            b.dropped += 1;
            return;
        }
        while b.records.len() >= b.capacity {
            b.records.pop_front();
            b.dropped += 1;
        }
        b.records.push_back(r);
    }
}

/// Capacity of the [`global`] log.
pub const GLOBAL_CAPACITY: usize = 10_000;

/// The process-wide log of blocks that were given no sink of their own.
pub fn global() -> &'static MemoryLog {
    static G: OnceLock<MemoryLog> = OnceLock::new();
    G.get_or_init(|| MemoryLog::bounded(GLOBAL_CAPACITY))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(i: usize) -> LogRecord {
        LogRecord { instance: "a".into(), category: "c".into(), level: Level::Info, message: format!("m{i}") }
    }

    #[test]
    fn a_bounded_log_keeps_the_newest_records_and_counts_the_dropped() {
        let log = MemoryLog::bounded(2);
        for i in 0..5 {
            log.record(rec(i));
        }
        let kept: Vec<String> = log.records().into_iter().map(|r| r.message).collect();
        assert_eq!(kept, ["m3", "m4"]);
        assert_eq!(log.dropped(), 3);
        assert_eq!(log.take().len(), 2);
        assert!(log.records().is_empty());
        assert_eq!(rec(7).to_string(), "[Info] a (c): m7");
    }
}
