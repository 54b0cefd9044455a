//! Out-of-process FMUs: an FMU instance in a host process of its own, behind a
//! proxy [`Block`] in the caller's process, so that a crash, an `exit`, a hang or
//! runaway memory in the FMU costs that instance (an error naming the FMU, the
//! signal, the FMI function and the time), not the caller.
//!
//! ```no_run
//! use torsion_fmu::isolate::{self, IsolateOptions};
//! # fn main() -> Result<(), torsion_fmu::FmuError> {
//! isolate::serve_if_host(); // first line of `main`: this binary is also the host
//! let opt = IsolateOptions { call_timeout: std::time::Duration::from_secs(5), ..Default::default() };
//! let plant = isolate::instantiate("plant.fmu", "plant", &Default::default(), &opt)?;
//! # Ok(()) }
//! ```
//!
//! - **Host**: a binary that calls [`serve_if_host`] first in `main` (the
//!   `torsion` binary, the perf `compare` binary, `torsion-fmu-host` of this
//!   crate). Started as `<host> __torsion-fmu-host`, it opens the FMUs with the
//!   in-process importer ([`crate::Fmu`], [`crate::FmuBlock`]) and runs each
//!   [`Block`] call there on a copy of the value vector: the numbers are those of
//!   the in-process importer by construction (the same code on the same bits),
//!   snapshots included.
//! - **One host per system**: the instances of a [`Group`] share one host (a
//!   system description makes one group for its isolated FMUs; [`block`] makes a
//!   group of one). A fault ends the host and the calls of every instance of the
//!   group; the message names the instance whose call was in flight.
//! - **Exchange**: one `memfd` area mapped by both (`os`), one request per
//!   [`Block`] call (`link`): the whole value vector in and out (inputs set, step,
//!   outputs read in one go); no socket, no serialization on the step path. Each
//!   side spins briefly for the other (a bounded, adaptive budget), then sleeps on
//!   a `futex`.
//! - **Faults**: the parent looks at the host between sleeps (`waitpid`); death
//!   by a signal or an exit becomes [`IsolatedBlock`]'s error (and that of every
//!   later call), a call longer than [`IsolateOptions::call_timeout`] kills the
//!   host; the host's address space is bounded (`RLIMIT_AS` =
//!   [`IsolateOptions::memory_limit`]); the bound is in every crash message. The
//!   host is killed when its parent dies (`PR_SET_PDEATHSIG`) and reaped when the
//!   last proxy of its group is dropped; its stdout and stderr go to a pipe whose last
//!   [`OUTPUT_TAIL`] bytes are kept for the crash message, never to the caller's
//!   output. The FMU's log records reach the instance's log sink after each call.
//!
//! See docs/fmi.md ("Isolation") for the cost and the limits.
#![deny(unsafe_code)] // `os` (the OS ABI) allows it locally

mod host;
mod link;
mod os;

use crate::error::FmuError;
use crate::fmu::InstanceOptions;
use crate::me::{Interface, Method, SolverOptions};
use link::w;
use os::Shared;
use serde::{Deserialize, Serialize};
use std::io::Read;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};
use torsion_core::log::{Level, LogRecord, LogSink};
use torsion_core::{Block, BlockError, BlockSpec, Causality, Instance};

/// The first argument a host is started with.
pub const HOST_ARG: &str = "__torsion-fmu-host";
/// Environment variable naming the host program (overrides the search of [`host_program`]).
pub const HOST_ENV: &str = "TORSION_FMU_HOST";
/// Default [`IsolateOptions::call_timeout`]: 60 s.
pub const DEFAULT_CALL_TIMEOUT: Duration = Duration::from_secs(60);
/// Default [`IsolateOptions::memory_limit`]: 2 GiB of address space.
pub const DEFAULT_MEMORY_LIMIT: u64 = 2 << 30;
/// Bytes of the host's stdout and stderr kept for the crash message.
pub const OUTPUT_TAIL: usize = 2048;

/// How an isolated instance is run.
#[derive(Debug, Clone, PartialEq)]
pub struct IsolateOptions {
    /// Longest a single call into the host may take (open and instantiate
    /// included); the host is killed after it. Default [`DEFAULT_CALL_TIMEOUT`].
    pub call_timeout: Duration,
    /// Bound of the host's address space in bytes (`RLIMIT_AS`; the host binary,
    /// the FMU and the exchange area of about 64 MiB count). Default [`DEFAULT_MEMORY_LIMIT`].
    pub memory_limit: u64,
    /// The host program (default: [`host_program`]).
    pub host: Option<PathBuf>,
}

impl Default for IsolateOptions {
    fn default() -> Self {
        IsolateOptions { call_timeout: DEFAULT_CALL_TIMEOUT, memory_limit: DEFAULT_MEMORY_LIMIT, host: None }
    }
}

/// A call of the proxy to the host.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Op {
    Open = 1,
    Configure,
    Initialize,
    Evaluate,
    DoStep,
    State,
    SetState,
    /// Free one instance.
    Free,
    /// End the host.
    Exit,
    /// The posted steps of several instances, one after the other ([`link::entry`]).
    Steps,
}

impl Op {
    fn from_u32(x: u32) -> Option<Op> {
        [
            Op::Open,
            Op::Configure,
            Op::Initialize,
            Op::Evaluate,
            Op::DoStep,
            Op::State,
            Op::SetState,
            Op::Free,
            Op::Exit,
            Op::Steps,
        ]
        .into_iter()
        .find(|o| *o as u32 == x)
    }
    /// The `Block` call, for a message when the host died outside an FMI function.
    fn what(self) -> &'static str {
        match self {
            Op::Open => "opening the FMU",
            Op::Configure => "configure",
            Op::Initialize => "initialize",
            Op::Evaluate => "evaluate",
            Op::DoStep | Op::Steps => "do_step",
            Op::State => "saving the state",
            Op::SetState => "restoring the state",
            Op::Free => "freeing the instance",
            Op::Exit => "freeing the instances",
        }
    }
}

/// The interface of an instance ([`crate::me::Interface`]) as a request carries it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
enum Wire {
    Default,
    CoSimulation,
    ModelExchange { method: String, rtol: f64, atol: f64, max_step: Option<f64> },
}

impl Wire {
    fn of(i: &Interface) -> Wire {
        match i {
            Interface::Default => Wire::Default,
            Interface::CoSimulation => Wire::CoSimulation,
            Interface::ModelExchange(s) => Wire::ModelExchange {
                method: s.method.name().to_string(),
                rtol: s.rtol,
                atol: s.atol,
                max_step: s.max_step,
            },
        }
    }

    fn interface(&self) -> Result<Interface, String> {
        Ok(match self {
            Wire::Default => Interface::Default,
            Wire::CoSimulation => Interface::CoSimulation,
            Wire::ModelExchange { method, rtol, atol, max_step } => Interface::ModelExchange(SolverOptions {
                method: Method::parse(method).ok_or_else(|| format!("unknown solver \"{method}\""))?,
                rtol: *rtol,
                atol: *atol,
                max_step: *max_step,
            }),
        })
    }
}

#[derive(Serialize, Deserialize)]
struct OpenRequest {
    path: PathBuf,
    /// Co-Simulation, Model Exchange (the host runs torsion's solver), or Co-Simulation when
    /// the FMU has it.
    interface: Wire,
    /// The folder the host unpacks the FMU into: the proxy's, so that it is removed even when the
    /// host dies without cleaning up.
    temp_root: PathBuf,
    name: String,
    debug_log: bool,
}

#[derive(Serialize, Deserialize)]
struct OpenReply {
    /// The instance's index in the host.
    index: u32,
    spec: BlockSpec,
    sample_time: Option<f64>,
    model: String,
    v3: bool,
}

static SELF_HOST: AtomicBool = AtomicBool::new(false);

/// Call first in `main`: when the process was started as a host
/// (`<program> __torsion-fmu-host`) serve the parent and exit; otherwise note that
/// this program can be its own host ([`host_program`]) and return.
pub fn serve_if_host() {
    if std::env::args_os().nth(1).is_some_and(|a| a == HOST_ARG) {
        std::process::exit(host::run());
    }
    SELF_HOST.store(true, Ordering::Relaxed);
}

/// The host program: `$TORSION_FMU_HOST` if set; else this program if it called
/// [`serve_if_host`]; else `torsion-fmu-host` next to this program or one folder
/// up (a test binary in cargo's `target/<profile>/deps`).
pub fn host_program() -> Result<PathBuf, String> {
    if let Some(p) = std::env::var_os(HOST_ENV) {
        return Ok(PathBuf::from(p));
    }
    let exe = std::env::current_exe().map_err(|e| format!("cannot find this program: {e}"))?;
    if SELF_HOST.load(Ordering::Relaxed) {
        return Ok(exe);
    }
    let name = format!("torsion-fmu-host{}", std::env::consts::EXE_SUFFIX);
    let dirs: Vec<PathBuf> = exe.parent().into_iter().flat_map(|d| [d.to_path_buf(), d.join("..")]).collect();
    dirs.iter().map(|d| d.join(&name)).find(|p| p.is_file()).ok_or_else(|| {
        let looked: Vec<String> = dirs.iter().map(|d| d.display().to_string()).collect();
        format!("no FMU host program: set {HOST_ENV}, or put {name} in {}", looked.join(" or "))
    })
}

/// Hosts are started from this one thread, which lives as long as the process:
/// `PR_SET_PDEATHSIG` fires when the *thread* that forked ends, so a host made by a
/// short-lived worker thread would be killed with it.
type SpawnJob = Box<dyn FnOnce() -> std::io::Result<Child> + Send>;

fn spawn_on_spawner(job: SpawnJob) -> std::io::Result<Child> {
    type Req = (SpawnJob, mpsc::Sender<std::io::Result<Child>>);
    static TX: OnceLock<Mutex<mpsc::Sender<Req>>> = OnceLock::new();
    let tx = TX.get_or_init(|| {
        let (tx, rx) = mpsc::channel::<Req>();
        std::thread::Builder::new()
            .name("torsion-fmu-spawner".into())
            .spawn(move || {
                for (job, back) in rx {
                    let _ = back.send(job());
                }
            })
            .expect("cannot start the FMU host spawner thread");
        Mutex::new(tx)
    });
    let (back, answer) = mpsc::channel();
    tx.lock()
        .unwrap_or_else(|p| p.into_inner())
        .send((job, back))
        .map_err(|_| std::io::Error::other("spawner gone"))?;
    answer.recv().map_err(|_| std::io::Error::other("spawner gone"))?
}

/// Name of a signal for messages.
fn signal_name(s: i32) -> String {
    let n = match s {
        1 => "SIGHUP",
        2 => "SIGINT",
        4 => "SIGILL",
        5 => "SIGTRAP",
        6 => "SIGABRT",
        7 => "SIGBUS",
        8 => "SIGFPE",
        9 => "SIGKILL",
        11 => "SIGSEGV",
        13 => "SIGPIPE",
        15 => "SIGTERM",
        24 => "SIGXCPU",
        25 => "SIGXFSZ",
        31 => "SIGSYS",
        _ => return format!("signal {s}"),
    };
    n.to_string()
}

/// A running host: the process, its exchange area, the tail of its output.
struct Host {
    area: Shared,
    child: Child,
    seq: u32,
    spin: link::Spin,
    tail: Arc<Mutex<Vec<u8>>>,
    drain: Option<std::thread::JoinHandle<()>>,
}

/// Why a host is gone.
#[derive(Clone)]
enum Death {
    /// It ended (a signal, an exit, a failure to watch it): what happened, e.g. `crashed (SIGSEGV)`.
    Ended(String),
    /// A call took longer than the timeout (s); the host was killed.
    Timeout(f64),
}

/// Why a call did not complete.
enum Fault {
    /// The host is gone or was killed.
    Dead(Death),
    /// The call returned a block error.
    Block(BlockError),
    /// Open only: the FMU may be instantiated once per process and is, in this host.
    OnlyOnce(String),
}

impl Host {
    fn start(program: &Path, memory_limit: u64) -> Result<Host, String> {
        let area = Shared::create(link::AREA).map_err(|e| format!("cannot make the exchange area: {e}"))?;
        let (r, wr) = rustix::pipe::pipe_with(rustix::pipe::PipeFlags::CLOEXEC)
            .map_err(|e| format!("cannot make a pipe for the host's output: {e}"))?;
        let wr2 = wr.try_clone().map_err(|e| e.to_string())?;
        let mut cmd = Command::new(program);
        cmd.arg(HOST_ARG).stdin(Stdio::null()).stdout(Stdio::from(wr)).stderr(Stdio::from(wr2));
        let dup = area.try_clone_fd().map_err(|e| e.to_string())?;
        let child = spawn_on_spawner(Box::new(move || os::spawn(&mut cmd, dup, memory_limit)))
            .map_err(|e| format!("cannot start the FMU host {}: {e}", program.display()))?;
        let tail = Arc::new(Mutex::new(Vec::new()));
        let t2 = tail.clone();
        let drain = std::thread::Builder::new()
            .name("torsion-fmu-host-output".into())
            .spawn(move || {
                let mut f = std::fs::File::from(r);
                let mut buf = [0u8; 4096];
                while let Ok(n) = f.read(&mut buf) {
                    if n == 0 {
                        break;
                    }
                    let mut t = t2.lock().unwrap_or_else(|p| p.into_inner());
                    t.extend_from_slice(&buf[..n]);
                    let excess = t.len().saturating_sub(OUTPUT_TAIL);
                    t.drain(..excess);
                }
            })
            .ok();
        Ok(Host { area, child, seq: 0, spin: link::Spin::parent(), tail, drain })
    }

    /// Run one call: `op` for instance `inst` with the operands already in the area.
    /// `Err(Fault::Dead)` when the host died, exited or was killed after `timeout`.
    fn call(&mut self, op: Op, inst: u32, timeout: Duration) -> Result<(), Fault> {
        self.call_with(op, inst, &|_| timeout)
    }

    /// [`Host::call`] with the timeout of the batch entry the host is at ([`w::CUR`]),
    /// counted from when the parent saw it start.
    fn call_with(&mut self, op: Op, inst: u32, timeout: &dyn Fn(usize) -> Duration) -> Result<(), Fault> {
        let a = &self.area;
        a.word(w::CUR).store(0, Ordering::Relaxed);
        a.word(w::OP).store(op as u32, Ordering::Relaxed);
        a.word(w::INST).store(inst, Ordering::Relaxed);
        self.seq = self.seq.wrapping_add(1);
        let seq = self.seq;
        link::publish(a, w::REQ, w::REQ_SLEEP, seq);
        let (mut start, mut cur) = (Instant::now(), 0);
        let child = &mut self.child;
        let r = link::wait_for(a, w::RESP, w::RESP_SLEEP, seq, &mut self.spin, Some(link::SLICE), || {
            match child.try_wait() {
                Ok(Some(st)) => return Err(Death::Ended(Self::death(st))),
                Ok(None) => {}
                Err(e) => return Err(Death::Ended(format!("could not be watched ({e})"))),
            }
            let at = a.word(w::CUR).load(Ordering::Relaxed) as usize;
            if at != cur {
                (start, cur) = (Instant::now(), at);
            }
            let limit = timeout(cur);
            if start.elapsed() > limit {
                let _ = child.kill();
                let _ = child.wait();
                return Err(Death::Timeout(limit.as_secs_f64()));
            }
            Ok(())
        });
        r.map_err(Fault::Dead)?;
        match a.word(w::STATUS).load(Ordering::Relaxed) {
            link::status::OK => Ok(()),
            link::status::BAD_STATE => Err(Fault::Block(BlockError::BadState {
                expected: a.word(w::EXPECTED).load(Ordering::Relaxed) as usize,
                got: a.word(w::GOT).load(Ordering::Relaxed) as usize,
            })),
            link::status::ONLY_ONCE => Err(Fault::OnlyOnce(link::text(a))),
            link::status::TERMINATED => {
                let mut t = [f64::NAN];
                a.read_f64s(link::T, &mut t);
                Err(Fault::Block(BlockError::Terminated { t: t[0], reason: link::text(a) }))
            }
            _ => Err(Fault::Block(BlockError::Other(link::text(a)))),
        }
    }

    fn death(st: std::process::ExitStatus) -> String {
        match (st.signal(), st.code()) {
            (Some(s), _) => format!("crashed ({})", signal_name(s)),
            (None, Some(c)) => format!("ended the host process (exit status {c})"),
            _ => format!("ended the host process ({st})"),
        }
    }

    fn output_tail(&self) -> String {
        let t = self.tail.lock().unwrap_or_else(|p| p.into_inner());
        let s = String::from_utf8_lossy(&t);
        let s = s.trim();
        let mut lines: Vec<&str> = s.lines().rev().take(3).collect();
        lines.reverse();
        lines.join(" | ")
    }

    /// Stop the host (an exit request, then a kill) and reap it.
    fn stop(&mut self, timeout: Duration) {
        if matches!(self.child.try_wait(), Ok(None)) {
            let _ = self.call(Op::Exit, 0, timeout.min(Duration::from_secs(5)));
            let until = Instant::now() + Duration::from_secs(1);
            while matches!(self.child.try_wait(), Ok(None)) && Instant::now() < until {
                std::thread::sleep(Duration::from_millis(1));
            }
            let _ = self.child.kill();
        }
        let _ = self.child.wait();
        self.settle_output();
    }

    /// Give the output thread up to 200 ms to read what a finished host wrote (it is
    /// not joined: a process the FMU started may hold the pipe open).
    fn settle_output(&mut self) {
        let until = Instant::now() + Duration::from_millis(200);
        while self.drain.as_ref().is_some_and(|d| !d.is_finished()) && Instant::now() < until {
            std::thread::sleep(Duration::from_millis(1));
        }
        if self.drain.as_ref().is_some_and(|d| d.is_finished()) {
            let _ = self.drain.take().map(|d| d.join());
        }
    }
}

/// Why a group's host is gone: the message of the instance whose call was in flight.
#[derive(Clone)]
struct Gone {
    /// That instance.
    culprit: String,
    /// Its error message.
    message: String,
}

/// One host process and what its proxies share: the area, the unpack folder, why it died,
/// the posted steps.
struct Link {
    host: Host,
    memory_limit: u64,
    dead: Option<Gone>,
    /// Posted steps ([`IsolatedBlock::post_step`]) until their blocks take them: first those
    /// sent (with their results), then those not sent yet, whose values are in the area.
    batch: Vec<Entry>,
    /// Byte offset in the area after the last entry not sent yet.
    batch_end: usize,
    /// The host's unpack folder, removed after the host (declared last: dropped after `host`).
    unpack: tempfile::TempDir,
}

impl Link {
    fn start(opt: &GroupOptions) -> Result<Link, String> {
        let program = match &opt.host {
            Some(p) => p.clone(),
            None => host_program()?,
        };
        let unpack = tempfile::Builder::new()
            .prefix("torsion-fmu-host-")
            .tempdir()
            .map_err(|e| format!("cannot create a temporary folder: {e}"))?;
        let host = Host::start(&program, opt.memory_limit)?;
        Ok(Link { host, memory_limit: opt.memory_limit, dead: None, batch: Vec::new(), batch_end: 0, unpack })
    }

    /// Send the posted steps not sent yet in one exchange ([`Op::Steps`]) and keep their
    /// results (a dead host: the entry in flight gets the crash message, the later ones
    /// the gone host's).
    fn flush(&mut self) {
        let Some(first) = self.batch.iter().position(|e| e.done.is_none()) else { return };
        if let Some(g) = &self.dead {
            for e in &mut self.batch[first..] {
                e.done = Some(Err(gone_error(&e.who, g)));
            }
            return;
        }
        let count = self.batch.len() - first;
        self.host.area.write_f64s(link::DATA, &[count as f64]);
        let batch = &self.batch;
        let r = self.host.call_with(Op::Steps, 0, &|j| batch[(first + j).min(batch.len() - 1)].timeout);
        let a = &self.host.area;
        let (records, dropped) = link::take_log(a);
        for rec in records {
            if let Some(e) = self.batch[first..].iter_mut().find(|e| e.slot == rec.0) {
                e.log.push(rec);
            }
        }
        if dropped > 0 {
            self.batch[first].dropped = dropped;
        }
        let answered = match &r {
            Ok(()) => count,
            Err(Fault::Dead(_)) => (a.word(w::CUR).load(Ordering::Relaxed) as usize).min(count - 1),
            Err(_) => 0,
        };
        let mut text = 0;
        for e in &mut self.batch[first..first + answered] {
            let mut head = [0.0; link::ENTRY_HEAD];
            a.read_f64s(e.off, &mut head);
            let len = head[link::entry::TEXT_LEN] as usize;
            let msg = link::text_at(a, text, len);
            text += len;
            e.done = Some(match head[link::entry::STATUS] as u32 {
                link::status::OK => Ok(()),
                link::status::TERMINATED => Err(BlockError::Terminated { t: head[link::entry::AUX], reason: msg }),
                _ => Err(BlockError::Other(msg)),
            });
            e.back = true;
        }
        match r {
            Ok(()) => {}
            Err(Fault::Dead(death)) => {
                self.host.stop(Duration::ZERO);
                let e = &self.batch[first + answered];
                let message = dead_message(&self.host, &e.who, self.memory_limit, &death, Op::Steps, e.t);
                let g = Gone { culprit: e.who.name.clone(), message };
                for e in &mut self.batch[first + answered..] {
                    e.done = Some(Err(gone_error(&e.who, &g)));
                }
                self.dead = Some(g);
            }
            Err(Fault::Block(err)) => {
                for e in &mut self.batch[first..] {
                    e.done = Some(Err(err.clone()));
                }
            }
            Err(Fault::OnlyOnce(why)) => {
                for e in &mut self.batch[first..] {
                    e.done = Some(Err(BlockError::Other(why.clone())));
                }
            }
        }
    }

    /// Send what is posted, and move the values of the sent steps out of the area (for a
    /// call that needs the area before their blocks take them).
    fn settle(&mut self) {
        self.flush();
        let a = &self.host.area;
        for e in self.batch.iter_mut().filter(|e| e.back && e.saved.is_none()) {
            let mut v = vec![0.0; e.n];
            a.read_f64s(e.off + 8 * link::ENTRY_HEAD, &mut v);
            e.saved = Some(v);
        }
    }
}

/// A posted step in a [`Link`]'s batch.
struct Entry {
    /// The instance in the host.
    slot: u32,
    who: Arc<Who>,
    t: f64,
    timeout: Duration,
    /// Byte offset of its header in the area.
    off: usize,
    /// Number of values.
    n: usize,
    /// Sent: the result.
    done: Option<Result<(), BlockError>>,
    /// The values the host answered are to be copied back (it answered it).
    back: bool,
    /// Those values, when moved out of the area ([`Link::settle`]).
    saved: Option<Vec<f64>>,
    /// The host's log records of the step.
    log: Vec<link::Record>,
    /// Log records the host dropped in the exchange.
    dropped: u32,
}

impl Drop for Link {
    fn drop(&mut self) {
        if self.dead.is_none() {
            self.host.stop(DEFAULT_CALL_TIMEOUT);
        } else {
            self.host.stop(Duration::ZERO);
        }
        let _ = &self.unpack;
    }
}

type SharedLink = Arc<Mutex<Link>>;

fn lock(l: &SharedLink) -> std::sync::MutexGuard<'_, Link> {
    l.lock().unwrap_or_else(|p| p.into_inner())
}

/// What a [`Group`]'s host is started with.
#[derive(Debug, Clone, PartialEq)]
struct GroupOptions {
    memory_limit: u64,
    host: Option<PathBuf>,
}

/// The isolated instances that share one host process: the FMUs of one system (a
/// crash of one ends the host and with it the others of the group, whose calls then
/// fail with the crash message; the system stops at the first error anyway). A host
/// is started at the first [`Group::block`] and ends when the group and all its
/// blocks are dropped; a group whose host died starts a new one for its next block.
/// One host per system means one process to hand over to on every call, which the
/// handshake can do spinning (see docs/performance.md, "Isolated FMUs"). An FMU that
/// may be instantiated only once per process gets a host of its own for each further
/// instance. Cheap to clone (a handle).
#[derive(Clone)]
pub struct Group {
    opt: GroupOptions,
    cur: Arc<Mutex<Option<SharedLink>>>,
}

impl std::fmt::Debug for Group {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let pid = self.host_pid();
        f.debug_struct("Group").field("memory_limit", &self.opt.memory_limit).field("host_pid", &pid).finish()
    }
}

impl Group {
    /// A group whose host gets `opt.memory_limit` and runs `opt.host` (the call timeout is
    /// per block: [`Group::block`]). No process is started until the first block.
    pub fn new(opt: &IsolateOptions) -> Group {
        Group {
            opt: GroupOptions { memory_limit: opt.memory_limit, host: opt.host.clone() },
            cur: Arc::new(Mutex::new(None)),
        }
    }

    /// The process id of the group's host, if one runs.
    pub fn host_pid(&self) -> Option<u32> {
        let cur = self.cur.lock().unwrap_or_else(|p| p.into_inner());
        cur.as_ref().map(lock).filter(|l| l.dead.is_none()).map(|l| l.host.child.id())
    }

    /// The exchanges with the group's host since it started (one per forwarded `Block`
    /// call, one per batch of posted steps), for measurements; 0 without a running host.
    pub fn exchanges(&self) -> u64 {
        let cur = self.cur.lock().unwrap_or_else(|p| p.into_inner());
        cur.as_ref().map_or(0, |l| u64::from(lock(l).host.seq))
    }

    /// The group's running host, started if there is none (or it died).
    fn link(&self) -> Result<SharedLink, String> {
        let mut cur = self.cur.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(l) = cur.as_ref().filter(|l| lock(l).dead.is_none()) {
            return Ok(l.clone());
        }
        let l = Arc::new(Mutex::new(Link::start(&self.opt)?));
        *cur = Some(l.clone());
        Ok(l)
    }

    /// Instantiate the FMU at `path` as `name` in the group's host; each call into it
    /// may take `call_timeout` ([`IsolateOptions::call_timeout`]). Co-Simulation when the
    /// FMU has it, else Model Exchange ([`Group::block_as`]).
    pub fn block(
        &self,
        path: impl AsRef<Path>,
        name: &str,
        inst: &InstanceOptions,
        call_timeout: Duration,
    ) -> Result<IsolatedBlock, FmuError> {
        self.block_as(path, name, inst, &Interface::Default, call_timeout)
    }

    /// [`Group::block`] for the interface `interface` (as [`crate::me::instantiate`] takes
    /// it): a Model Exchange instance runs in the host with its solver
    /// ([`crate::me::MeBlock`]), behind the same step protocol as a Co-Simulation one.
    pub fn block_as(
        &self,
        path: impl AsRef<Path>,
        name: &str,
        inst: &InstanceOptions,
        interface: &Interface,
        call_timeout: Duration,
    ) -> Result<IsolatedBlock, FmuError> {
        let path = std::fs::canonicalize(path.as_ref())
            .map_err(|e| FmuError::Read { path: path.as_ref().to_path_buf(), why: e.to_string() })?;
        let err = |why: String| FmuError::Host { path: path.clone(), why };
        let link = self.link().map_err(err)?;
        let interface = Wire::of(interface);
        match open_in(&link, &path, name, inst, &interface, call_timeout) {
            Err(OpenFault::OnlyOnce(_)) => {
                let own = Arc::new(Mutex::new(Link::start(&self.opt).map_err(err)?));
                open_in(&own, &path, name, inst, &interface, call_timeout).map_err(|e| err(e.text()))
            }
            r => r.map_err(|e| err(e.text())),
        }
    }

    /// [`Group::block`] wrapped in a [`torsion_core::Instance`] named `name`.
    pub fn instantiate(
        &self,
        path: impl AsRef<Path>,
        name: &str,
        inst: &InstanceOptions,
        call_timeout: Duration,
    ) -> Result<Instance, FmuError> {
        self.instantiate_as(path, name, inst, &Interface::Default, call_timeout)
    }

    /// [`Group::block_as`] wrapped in a [`torsion_core::Instance`] named `name`.
    pub fn instantiate_as(
        &self,
        path: impl AsRef<Path>,
        name: &str,
        inst: &InstanceOptions,
        interface: &Interface,
        call_timeout: Duration,
    ) -> Result<Instance, FmuError> {
        Ok(Instance::new(name, Box::new(self.block_as(path, name, inst, interface, call_timeout)?)))
    }
}

enum OpenFault {
    Failed(String),
    OnlyOnce(String),
}

impl OpenFault {
    fn text(self) -> String {
        match self {
            OpenFault::Failed(s) | OpenFault::OnlyOnce(s) => s,
        }
    }
}

/// Open `path` as instance `name` in the host of `link`.
fn open_in(
    link: &SharedLink,
    path: &Path,
    name: &str,
    inst: &InstanceOptions,
    interface: &Wire,
    call_timeout: Duration,
) -> Result<IsolatedBlock, OpenFault> {
    let log = inst.log.clone().unwrap_or_else(|| Arc::new(torsion_core::log::global().clone()));
    let mut l = lock(link);
    l.settle();
    let req = OpenRequest {
        path: path.to_path_buf(),
        interface: interface.clone(),
        temp_root: l.unpack.path().to_path_buf(),
        name: name.to_string(),
        debug_log: inst.debug_log,
    };
    let mut buf = Vec::new();
    ciborium::into_writer(&req, &mut buf).map_err(|e| OpenFault::Failed(e.to_string()))?;
    link::put_bytes(&l.host.area, &buf).map_err(OpenFault::Failed)?;
    let r = l.host.call(Op::Open, 0, call_timeout);
    let records = forward_log(&l.host.area, &*log, name);
    let reply = match r {
        Ok(()) => ciborium::from_reader::<OpenReply, _>(&link::bytes(&l.host.area)[..])
            .map_err(|e| OpenFault::Failed(e.to_string()))?,
        Err(Fault::Block(e)) => return Err(OpenFault::Failed(e.to_string())),
        Err(Fault::OnlyOnce(why)) => return Err(OpenFault::OnlyOnce(why)),
        Err(Fault::Dead(death)) => {
            l.host.stop(Duration::ZERO);
            let at = link::call_name(&l.host.area);
            let at = if at.is_empty() { "opening the FMU" } else { &at };
            let out = l.host.output_tail();
            let msg = format!(
                "{}{}{}",
                match death {
                    Death::Ended(why) => format!("the FMU {why} in {at}"),
                    Death::Timeout(s) =>
                        format!("{at} did not return within {s} s (call_timeout); the host was killed"),
                },
                if records.is_empty() { String::new() } else { format!("; last log message: {records}") },
                if out.is_empty() { String::new() } else { format!("; its output: {out}") }
            );
            l.dead = Some(Gone { culprit: name.to_string(), message: msg.clone() });
            return Err(OpenFault::Failed(msg));
        }
    };
    drop(l);
    Ok(IsolatedBlock {
        evaluates: reply.spec.vars.iter().any(|v| {
            !v.depends_on.is_empty()
                || (v.causality == Causality::Local && v.variability != torsion_core::Variability::Fixed)
        }),
        dirty: false,
        spec: reply.spec,
        sample_time: reply.sample_time,
        who: Arc::new(Who { name: name.to_string(), model: reply.model, v3: reply.v3, last_log: Mutex::new(records) }),
        path: path.to_path_buf(),
        call_timeout,
        index: reply.index,
        link: link.clone(),
        t: 0.0,
        log,
    })
}

/// Who an isolated instance is, for messages: its name, model, FMI version, the last
/// message it logged.
struct Who {
    name: String,
    model: String,
    v3: bool,
    last_log: Mutex<String>,
}

impl Who {
    fn last_log(&self) -> String {
        let l = self.last_log.lock().unwrap_or_else(|p| p.into_inner());
        if l.is_empty() {
            "(none)".into()
        } else {
            l.clone()
        }
    }

    /// The FMI function (or `Block` call) of a message from the host's call name.
    fn function_name(&self, at: &str, op: Op) -> String {
        let p = if self.v3 { "fmi3" } else { "fmi2" };
        match at {
            "" => op.what().to_string(),
            "set" => format!("{p}Set{}", if self.v3 { "<type>" } else { "Real/Integer/Boolean" }),
            "get" => format!("{p}Get{}", if self.v3 { "<type>" } else { "Real/Integer/Boolean" }),
            "enter initialization mode" => format!("{p}EnterInitializationMode"),
            f => f.to_string(),
        }
    }
}

/// The error of a dead host, of the instance `who` whose call `op` at `t` was in flight:
/// FMU, model, what happened, where and when.
fn dead_message(host: &Host, who: &Who, memory_limit: u64, death: &Death, op: Op, t: f64) -> String {
    let at = who.function_name(&link::call_name(&host.area), op);
    let time = if t.is_finite() { format!(" at t = {t} s") } else { String::new() };
    let out = host.output_tail();
    let (name, model) = (&who.name, &who.model);
    let what = match death {
        Death::Ended(why) => format!("FMU '{name}' ({model}) {why} in {at}{time}"),
        Death::Timeout(s) => {
            format!(
                "FMU '{name}' ({model}): {at}{time} did not return within {s} s (call_timeout); the host was killed"
            )
        }
    };
    format!(
        "{what} (isolated: the host's address space is bounded to {} MiB); last log message: {}{}",
        memory_limit >> 20,
        who.last_log(),
        if out.is_empty() { String::new() } else { format!("; the host's last output: {out}") }
    )
}

/// The error of every call of `who` after the host is gone.
fn gone_error(who: &Who, g: &Gone) -> BlockError {
    if g.culprit == who.name {
        BlockError::Other(g.message.clone())
    } else {
        BlockError::Other(format!(
            "FMU '{}' ({}): its host process, shared with the isolated FMUs of this system, is gone: {}",
            who.name, who.model, g.message
        ))
    }
}

/// An FMU instance in a host process, behind [`Block`] (see the module doc).
/// `Send`, not `Sync`, like [`crate::FmuBlock`].
pub struct IsolatedBlock {
    spec: BlockSpec,
    sample_time: Option<f64>,
    who: Arc<Who>,
    path: PathBuf,
    call_timeout: Duration,
    /// The instance's index in its host.
    index: u32,
    link: SharedLink,
    /// Time of the last call that had one, for the messages of calls without one.
    t: f64,
    log: Arc<dyn LogSink>,
    /// The FMU has outputs that depend on inputs or locals that are not fixed: its
    /// `evaluate` reads something (see [`IsolatedBlock::evaluate`]).
    evaluates: bool,
    /// A `configure` or `set_state` since the last forwarded `evaluate` (after which the
    /// in-process importer's `evaluate` reads every output).
    dirty: bool,
}

/// Start a host of its own for the FMU at `path` and instantiate it there as `name`
/// (a [`Group`] of one; [`Group::block`] shares a host).
pub fn block(
    path: impl AsRef<Path>,
    name: &str,
    inst: &InstanceOptions,
    opt: &IsolateOptions,
) -> Result<IsolatedBlock, FmuError> {
    Group::new(opt).block(path, name, inst, opt.call_timeout)
}

/// [`block`] wrapped in a [`torsion_core::Instance`] named `name`.
pub fn instantiate(
    path: impl AsRef<Path>,
    name: &str,
    inst: &InstanceOptions,
    opt: &IsolateOptions,
) -> Result<Instance, FmuError> {
    Ok(Instance::new(name, Box::new(block(path, name, inst, opt)?)))
}

/// Hand the host's log records to `sink` as instance `instance`'s; returns the last message
/// (empty if none).
fn forward_records(records: Vec<link::Record>, dropped: u32, sink: &dyn LogSink, instance: &str) -> String {
    let mut last = String::new();
    for (_, level, category, message) in records {
        let level = match level {
            0 => Level::Info,
            1 => Level::Warning,
            _ => Level::Error,
        };
        last.clone_from(&message);
        sink.record(LogRecord { instance: instance.to_string(), category, level, message });
    }
    if dropped > 0 {
        sink.record(LogRecord {
            instance: instance.to_string(),
            category: "torsion".into(),
            level: Level::Warning,
            message: format!(
                "{dropped} log records of the FMU host were dropped ({} KiB per call)",
                link::LOG_CAP >> 10
            ),
        });
    }
    last
}

/// [`forward_records`] of the records in the area.
fn forward_log(a: &Shared, sink: &dyn LogSink, instance: &str) -> String {
    let (records, dropped) = link::take_log(a);
    forward_records(records, dropped, sink, instance)
}

impl IsolatedBlock {
    /// The process id of the host (while it runs; it may serve other instances of its [`Group`]).
    pub fn host_pid(&self) -> u32 {
        lock(&self.link).host.child.id()
    }

    /// The FMU file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// `modelName` of the FMU.
    pub fn model_name(&self) -> &str {
        &self.who.model
    }

    /// The last message the FMU logged for this instance (`(none)` if none).
    pub fn last_log(&self) -> String {
        self.who.last_log()
    }

    fn note_log(&self, last: String) {
        if !last.is_empty() {
            *self.who.last_log.lock().unwrap_or_else(|p| p.into_inner()) = last;
        }
    }

    /// One call with its operands and results (`io`); the log is forwarded and a fault
    /// becomes the instance's error.
    fn exchange(&mut self, op: Op, t: f64, io: Io<'_>) -> Result<(), BlockError> {
        if t.is_finite() {
            self.t = t;
        }
        let link = self.link.clone();
        let mut l = lock(&link);
        if !l.batch.is_empty() {
            l.settle();
        }
        if let Some(g) = &l.dead {
            return Err(gone_error(&self.who, g));
        }
        let a = &l.host.area;
        match &io {
            Io::Values { h, v, .. } => {
                a.write_f64s(link::T, &[t, *h]);
                link::put_f64s(a, v).map_err(BlockError::Other)?;
            }
            Io::Put(s) => link::put_f64s(a, s).map_err(BlockError::Other)?,
            Io::Get(_) | Io::Nothing => {}
        }
        let r = l.host.call(op, self.index, self.call_timeout);
        let a = &l.host.area;
        if matches!(r, Ok(()) | Err(Fault::Block(_))) {
            match io {
                Io::Values { v, back: true, .. } => a.read_f64s(link::DATA, v),
                Io::Get(out) if r.is_ok() => {
                    let start = out.len();
                    out.resize(start + link::n(a), 0.0);
                    a.read_f64s(link::DATA, &mut out[start..]);
                }
                _ => {}
            }
        }
        self.note_log(forward_log(a, &*self.log, &self.who.name));
        match r {
            Ok(()) => Ok(()),
            Err(Fault::Block(e)) => Err(e),
            Err(Fault::OnlyOnce(why)) => Err(BlockError::Other(why)),
            Err(Fault::Dead(death)) => {
                l.host.stop(Duration::ZERO);
                let message = dead_message(&l.host, &self.who, l.memory_limit, &death, op, self.t);
                l.dead = Some(Gone { culprit: self.who.name.clone(), message: message.clone() });
                Err(BlockError::Other(message))
            }
        }
    }
}

/// The operands and results of one [`IsolatedBlock::exchange`].
enum Io<'a> {
    /// The value vector in (with `t` and the step `h`), and out if `back`.
    Values { h: f64, v: &'a mut [f64], back: bool },
    /// A snapshot in.
    Put(&'a [f64]),
    /// A snapshot out (appended).
    Get(&'a mut Vec<f64>),
    /// Nothing.
    Nothing,
}

impl Block for IsolatedBlock {
    fn spec(&self) -> &BlockSpec {
        &self.spec
    }

    fn configure(&mut self, v: &[f64]) -> Result<(), BlockError> {
        self.dirty = true;
        let mut copy = v.to_vec();
        self.exchange(Op::Configure, f64::NAN, Io::Values { h: 0.0, v: &mut copy, back: false })
    }

    fn initialize(&mut self, t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.exchange(Op::Initialize, t0, Io::Values { h: 0.0, v, back: true })
    }

    /// Forwarded unless it would do nothing in the host: [`crate::FmuBlock::evaluate`] reads the
    /// feedthrough outputs and the locals that are not fixed, and after a retune or a restore
    /// every output; an FMU with neither and no retune or restore since the last evaluation
    /// costs no exchange (one fewer round trip per step for a source or a plant).
    fn evaluate(&mut self, t: f64, v: &mut [f64]) -> Result<(), BlockError> {
        if !self.evaluates && !self.dirty {
            return Ok(());
        }
        self.dirty = false;
        self.exchange(Op::Evaluate, t, Io::Values { h: 0.0, v, back: true })
    }

    fn do_step(&mut self, t: f64, h: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.exchange(Op::DoStep, t, Io::Values { h, v, back: true })
    }

    /// Only posts the step: its inputs go into the host's batch, which the first
    /// [`IsolatedBlock::finish_step`] of the group (or any other call into the host) sends
    /// in one exchange with the steps the other instances of the group posted.
    fn post_step(&mut self, t: f64, h: f64, v: &mut [f64]) -> Result<bool, BlockError> {
        self.t = t;
        let link = self.link.clone();
        let mut l = lock(&link);
        if let Some(g) = &l.dead {
            return Err(gone_error(&self.who, g));
        }
        if l.batch.iter().any(|e| e.slot == self.index || e.done.is_some()) {
            // An untaken step of this instance, or sent steps whose values are still in the area.
            l.settle();
            l.batch.retain(|e| e.slot != self.index);
        }
        if l.batch.iter().all(|e| e.done.is_some()) {
            l.batch_end = link::DATA + 8;
        }
        let (off, n) = (l.batch_end, v.len());
        let end = off + 8 * (link::ENTRY_HEAD + n);
        if end > link::DATA + link::DATA_CAP {
            return Err(BlockError::Other(format!(
                "FMU '{}' ({}): the posted steps of this system's isolated FMUs do not fit the exchange area ({} bytes)",
                self.who.name,
                self.who.model,
                link::DATA_CAP
            )));
        }
        let a = &l.host.area;
        a.write_f64s(off, &[f64::from(self.index), t, h, n as f64]);
        a.write_f64s(off + 8 * link::ENTRY_HEAD, v);
        l.batch_end = end;
        l.batch.push(Entry {
            slot: self.index,
            who: self.who.clone(),
            t,
            timeout: self.call_timeout,
            off,
            n,
            done: None,
            back: false,
            saved: None,
            log: Vec::new(),
            dropped: 0,
        });
        Ok(true)
    }

    fn finish_step(&mut self, v: &mut [f64]) -> Result<(), BlockError> {
        let link = self.link.clone();
        let mut l = lock(&link);
        let Some(pos) = l.batch.iter().position(|e| e.slot == self.index) else {
            return Err(BlockError::Other(format!(
                "FMU '{}' ({}): finish_step without a posted step",
                self.who.name, self.who.model
            )));
        };
        if l.batch[pos].done.is_none() {
            l.flush();
        }
        let e = l.batch.remove(pos);
        if e.back {
            match &e.saved {
                Some(s) => v.copy_from_slice(s),
                None => l.host.area.read_f64s(e.off + 8 * link::ENTRY_HEAD, v),
            }
        }
        drop(l);
        if !e.log.is_empty() || e.dropped > 0 {
            self.note_log(forward_records(e.log, e.dropped, &*self.log, &self.who.name));
        }
        e.done.unwrap_or_else(|| Err(BlockError::Other("the posted step was not sent".into())))
    }

    fn sample_time(&self) -> Option<f64> {
        self.sample_time
    }

    /// The snapshot of the instance in the host ([`crate::FmuBlock::state`]).
    fn state(&mut self, out: &mut Vec<f64>) -> Result<(), BlockError> {
        self.exchange(Op::State, f64::NAN, Io::Get(out))
    }

    fn set_state(&mut self, s: &[f64]) -> Result<(), BlockError> {
        self.dirty = true;
        self.exchange(Op::SetState, f64::NAN, Io::Put(s))
    }
}

impl Drop for IsolatedBlock {
    /// Free the instance in its host (the host itself ends with the last block of its group).
    fn drop(&mut self) {
        let _ = self.exchange(Op::Free, f64::NAN, Io::Nothing);
        let mut l = lock(&self.link);
        l.batch.retain(|e| e.slot != self.index);
    }
}
