//! The only `unsafe` code of the isolation layer: the shared exchange area
//! (a `memfd` mapped `MAP_SHARED` by parent and host) and the set-up of the host
//! process between `fork` and `exec`.
//!
//! - [`Shared`] owns one mapping of a fixed length for its whole life; every
//!   access goes through a bounds-checked copy ([`Shared::read`], [`Shared::write`])
//!   or one of the [`WORDS`] atomic words at the start ([`Shared::word`]). The two
//!   processes never touch the same bytes at the same time except through those
//!   atomics: the handshake (`super::link`) hands the area over with
//!   release/acquire on a sequence word before and after each call.
//! - [`spawn`] installs, in the child before `exec`: the exchange area on file
//!   descriptor [`HOST_FD`], `PR_SET_PDEATHSIG = SIGKILL` (the host dies with the
//!   thread that made it; `super::spawner` makes hosts from one thread that lives
//!   as long as the process), a check that the parent is still the one that
//!   forked (else the host exits at once), and the `RLIMIT_AS` bound. Only
//!   async-signal-safe system calls run there (rustix's raw syscalls, no allocation).
#![allow(unsafe_code)] // an OS ABI module: each unsafe block carries a `// SAFETY:` comment

use rustix::fd::{AsFd, FromRawFd, OwnedFd};
use rustix::mm::{MapFlags, ProtFlags};
use std::io;
use std::os::unix::process::CommandExt;
use std::process::{Child, Command};
use std::ptr::NonNull;
use std::sync::atomic::AtomicU32;

/// File descriptor of the exchange area in the host.
pub const HOST_FD: i32 = 3;
/// Number of atomic words at the start of the area.
pub const WORDS: usize = 16;

/// One `MAP_SHARED` mapping of a memfd (see the module doc).
pub struct Shared {
    ptr: NonNull<u8>,
    len: usize,
    fd: OwnedFd,
}

// SAFETY: the mapping is plain shared memory owned by `Shared` for its whole life;
// access from several threads goes through atomics or copies under the handshake,
// which orders them (see the module doc).
unsafe impl Send for Shared {}
// SAFETY: as for `Send`: `&Shared` offers only atomic words and bounds-checked copies.
unsafe impl Sync for Shared {}

impl Shared {
    /// A new zeroed area of `len` bytes (pages are allocated when first touched).
    pub fn create(len: usize) -> io::Result<Shared> {
        let fd = rustix::fs::memfd_create("torsion-fmu-host", rustix::fs::MemfdFlags::CLOEXEC)?;
        rustix::fs::ftruncate(&fd, len as u64)?;
        Self::map(fd, len)
    }

    /// The area the parent put on [`HOST_FD`] (in the host).
    pub fn inherited() -> io::Result<Shared> {
        // SAFETY: the host owns `HOST_FD` from its start (installed by `spawn` before
        // exec, used by nothing else in the host); it is wrapped once, here.
        let fd = unsafe { OwnedFd::from_raw_fd(HOST_FD) };
        let len = rustix::fs::fstat(&fd)?.st_size as usize;
        Self::map(fd, len)
    }

    fn map(fd: OwnedFd, len: usize) -> io::Result<Shared> {
        if len < WORDS * 4 {
            return Err(io::Error::new(io::ErrorKind::InvalidInput, format!("exchange area of {len} bytes")));
        }
        // SAFETY: a fresh mapping chosen by the kernel (no fixed address), of a file of
        // at least `len` bytes; it is unmapped only in `Drop`.
        let p = unsafe {
            rustix::mm::mmap(std::ptr::null_mut(), len, ProtFlags::READ | ProtFlags::WRITE, MapFlags::SHARED, &fd, 0)?
        };
        let ptr = NonNull::new(p.cast::<u8>()).ok_or_else(|| io::Error::other("mmap returned NULL"))?;
        Ok(Shared { ptr, len, fd })
    }

    /// A second descriptor of the area's memfd (for [`spawn`]).
    pub fn try_clone_fd(&self) -> io::Result<OwnedFd> {
        self.fd.try_clone()
    }

    /// Atomic word `i` (< [`WORDS`]) at byte `4 i`.
    pub fn word(&self, i: usize) -> &AtomicU32 {
        assert!(i < WORDS, "word {i} of {WORDS}");
        // SAFETY: in bounds (checked), 4-aligned (the mapping is page-aligned), and only
        // ever accessed as `AtomicU32` by both processes; lives as long as `&self`.
        unsafe { &*self.ptr.as_ptr().add(4 * i).cast::<AtomicU32>() }
    }

    fn check(&self, off: usize, n: usize) {
        assert!(
            off >= WORDS * 4 && off.checked_add(n).is_some_and(|e| e <= self.len),
            "area {off}+{n} of {}",
            self.len
        );
    }

    /// Copy `dst.len()` bytes from offset `off` (past the words).
    pub fn read(&self, off: usize, dst: &mut [u8]) {
        self.check(off, dst.len());
        // SAFETY: the range is inside the mapping (checked) and the handshake gives it to
        // this side for now (module doc); `dst` is a distinct local buffer.
        unsafe { std::ptr::copy_nonoverlapping(self.ptr.as_ptr().add(off), dst.as_mut_ptr(), dst.len()) }
    }

    /// Copy `src` to offset `off` (past the words).
    pub fn write(&self, off: usize, src: &[u8]) {
        self.check(off, src.len());
        // SAFETY: as for `read`, in the other direction.
        unsafe { std::ptr::copy_nonoverlapping(src.as_ptr(), self.ptr.as_ptr().add(off), src.len()) }
    }

    /// Copy `f64`s from offset `off` (8-aligned) into `dst`.
    pub fn read_f64s(&self, off: usize, dst: &mut [f64]) {
        assert_eq!(off & 7, 0, "unaligned offset {off}");
        self.check(off, dst.len() * 8);
        // SAFETY: as for `read`; `f64` has no invalid bit patterns and `off` is aligned.
        unsafe { std::ptr::copy_nonoverlapping(self.ptr.as_ptr().add(off).cast::<f64>(), dst.as_mut_ptr(), dst.len()) }
    }

    /// Copy `src` to offset `off` (8-aligned).
    pub fn write_f64s(&self, off: usize, src: &[f64]) {
        assert_eq!(off & 7, 0, "unaligned offset {off}");
        self.check(off, src.len() * 8);
        // SAFETY: as for `read_f64s`, in the other direction.
        unsafe { std::ptr::copy_nonoverlapping(src.as_ptr(), self.ptr.as_ptr().add(off).cast::<f64>(), src.len()) }
    }
}

impl Drop for Shared {
    fn drop(&mut self) {
        // SAFETY: the mapping made in `map`, unmapped once; no reference into it outlives
        // `self` (`word` borrows `self`).
        let _ = unsafe { rustix::mm::munmap(self.ptr.as_ptr().cast(), self.len) };
    }
}

/// Start `cmd` as a host: the area's memfd `fd` ([`Shared::try_clone_fd`]) on
/// [`HOST_FD`], killed when the spawning thread ends, address space bounded to
/// `memory_limit` bytes (see the module doc).
pub fn spawn(cmd: &mut Command, fd: OwnedFd, memory_limit: u64) -> io::Result<Child> {
    let parent = rustix::process::getpid();
    let limit = rustix::process::Rlimit { current: Some(memory_limit), maximum: Some(memory_limit) };
    let hook = move || -> io::Result<()> {
        use rustix::process::{set_parent_process_death_signal, setrlimit, Resource, Rlimit};
        set_parent_process_death_signal(Some(rustix::process::Signal::KILL))?;
        if rustix::process::getppid() != Some(parent) {
            // The parent died before the death signal was armed.
            return Err(io::Error::other("the parent is gone"));
        }
        if rustix::fd::AsRawFd::as_raw_fd(&fd) == HOST_FD {
            rustix::io::fcntl_setfd(&fd, rustix::io::FdFlags::empty())?;
        } else {
            // SAFETY: `HOST_FD` in the forked child; whatever it held there is replaced by
            // `dup2`, and the wrapper is forgotten so it is not closed again.
            let mut target = unsafe { OwnedFd::from_raw_fd(HOST_FD) };
            let r = rustix::io::dup2(fd.as_fd(), &mut target);
            std::mem::forget(target);
            r?;
        }
        setrlimit(Resource::As, Rlimit { ..limit })?;
        Ok(())
    };
    // SAFETY: the hook runs between fork and exec and makes only raw system calls
    // (prctl, getppid, fcntl, dup2, setrlimit): no allocation, no lock, async-signal-safe.
    unsafe { cmd.pre_exec(hook) };
    cmd.spawn()
}
