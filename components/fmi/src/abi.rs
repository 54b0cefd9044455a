//! Checked C-ABI helpers shared by the FMI 2.0 ([`crate::ffi`]) and FMI 3.0
//! ([`crate::ffi3`]) entry points. With those two modules this is the only
//! `unsafe` code of the crate, and it only (1) checks that an instance or
//! FMU-state pointer is one this library handed out, has not freed, and (for
//! instances) was created by the same FMI version's function set (registries
//! below), (2) turns `(pointer, length)` pairs into slices after null,
//! alignment and size checks, (3) reads C strings and (4) calls the importer's
//! logger. Everything else is [`crate::slave::Slave`].
//!
//! [`call`] runs an entry point's body inside `catch_unwind` after the
//! allowed-state mask check; a panic is logged and answered with Error, and
//! the instance enters the `Error` state.
//!
//! FMU states are owned by the instance whose `GetFMUstate` / `DeserializeFMUstate`
//! created them: any instance of the library may use or free them, and
//! `FreeInstance` frees those the importer has not freed.
#![allow(unsafe_code)] // an FMI C ABI module: each unsafe block carries a `// SAFETY:` comment

use crate::fmustate::SavedState;
use crate::slave::{FmiVersion, Slave, State};
use std::collections::BTreeMap;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, MutexGuard};

/// `fmi2Status` / `fmi3Status` (the same values in both versions).
pub type Status = c_int;
/// `fmi2OK` / `fmi3OK`.
pub const OK: Status = 0;
/// `fmi2Warning` / `fmi3Warning`.
pub const WARNING: Status = 1;
/// `fmi2Discard` / `fmi3Discard`.
pub const DISCARD: Status = 2;
/// `fmi2Error` / `fmi3Error`: every refused or failed call answers this.
pub const ERROR: Status = 3;
/// `fmi2Fatal` / `fmi3Fatal`.
pub const FATAL: Status = 4;

/// Sanity bound for announced array lengths.
pub const MAX_LEN: usize = 1 << 24;

/// `fmi2CallbackLogger` (C variadic; the message is passed as a format string with `%` doubled).
pub type Logger2 = torsion_fmi_schema::c::fmi2CallbackLogger;
/// `fmi3LogMessageCallback`.
pub type Logger3 = torsion_fmi_schema::c::fmi3LogMessageCallback;

/// Where an instance's messages go.
#[derive(Clone, Copy)]
pub enum Sink {
    /// The `logger` of the FMI 2.0 `fmi2CallbackFunctions` (`None`: messages are dropped).
    Fmi2(Option<Logger2>),
    /// The `logMessage` callback of FMI 3.0 instantiation (`None`: messages are dropped).
    Fmi3(Option<Logger3>),
}

/// What an instance pointer points to.
pub struct Component {
    /// The `instanceName`, passed to the FMI 2.0 logger.
    pub name: CString,
    /// The importer's logger.
    sink: Sink,
    /// `componentEnvironment` (FMI 2.0) / `instanceEnvironment` (FMI 3.0), passed back to the logger.
    env: *mut c_void,
    /// The instance itself.
    pub slave: Slave,
}

/// Instance pointers handed out, with the FMI version that created them.
static LIVE: Mutex<BTreeMap<usize, FmiVersion>> = Mutex::new(BTreeMap::new());

/// Number of slots of [`RECENT`].
const RECENT_SLOTS: usize = 64;
/// A lock-free front of [`LIVE`] for the lookup of every call: slot `recent_slot(p)` holds
/// `p | 1` (FMI 3.0) or `p` (FMI 2.0) of a registered instance `p` (instance pointers are
/// aligned, so the low bit is free), or 0. Written only under the [`LIVE`] lock — when an
/// instance is registered or found there, cleared when it is unregistered — so a pointer
/// found here is registered; two instances that share a slot take turns in it, and a pointer
/// not found here is looked up in [`LIVE`].
static RECENT: [AtomicUsize; RECENT_SLOTS] = [const { AtomicUsize::new(0) }; RECENT_SLOTS];

#[inline]
fn recent_slot(p: usize) -> &'static AtomicUsize {
    // Fibonacci hashing: the top 6 bits of the product spread pointers that differ in any bit.
    &RECENT[(p as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) as usize >> (usize::BITS - 6)]
}

fn tagged(p: usize, api: FmiVersion) -> usize {
    p | usize::from(api == FmiVersion::Fmi3)
}
/// FMU-state pointers handed out, with the instance that owns them.
static STATES: Mutex<BTreeMap<usize, usize>> = Mutex::new(BTreeMap::new());

fn registry<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

fn c_text(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).unwrap_or_default()
}

/// Send a message to the importer's logger (if any).
///
/// # Safety
/// `sink` and `env` must be what the importer passed at instantiation.
pub unsafe fn emit(sink: Sink, env: *mut c_void, name: &CStr, status: Status, category: &str, msg: &str) {
    let cat = c_text(category);
    match sink {
        Sink::Fmi2(Some(log)) => {
            let m = c_text(&msg.replace('%', "%%"));
            // SAFETY: the logger and environment are what the importer passed to fmi2Instantiate;
            // all strings are NUL-terminated and live for the call.
            unsafe { log(env, name.as_ptr(), status, cat.as_ptr(), m.as_ptr()) }
        }
        Sink::Fmi3(Some(log)) => {
            let m = c_text(msg);
            // SAFETY: as above, for fmi3Instantiate*.
            unsafe { log(env, status, cat.as_ptr(), m.as_ptr()) }
        }
        _ => {}
    }
}

impl Component {
    /// An instance that logs through `sink` with `env`.
    ///
    /// # Safety
    /// `sink` and `env` are what the importer passed at instantiation: [`Component::log`] passes
    /// `env` to the logger for as long as the component lives.
    pub unsafe fn new(name: CString, sink: Sink, env: *mut c_void, slave: Slave) -> Component {
        Component { name, sink, env, slave }
    }

    /// Send `msg` to this instance's logger ([`emit`]).
    pub fn log(&self, status: Status, category: &str, msg: &str) {
        // SAFETY: the sink and environment are the importer's (the contract of `Component::new`,
        // the only way to set them).
        unsafe { emit(self.sink, self.env, &self.name, status, category, msg) }
    }
}

/// Safe code can neither make a [`Component`] log through a forged logger or environment nor read
/// category strings through [`check_categories`]:
///
/// ```compile_fail
/// use torsion_fmi::abi::{Component, Sink};
/// fn forge(slave: torsion_fmi::slave::Slave) -> Component {
///     Component { name: Default::default(), sink: Sink::Fmi3(None), env: std::ptr::null_mut(), slave }
/// }
/// ```
///
/// ```compile_fail
/// let cats = [c"logAll".as_ptr()];
/// let _ = torsion_fmi::abi::check_categories("f", &cats);
/// ```
///
/// The same through `unsafe`, with the contracts kept, compiles and runs:
///
/// ```
/// use torsion_fmi::abi::{check_categories, Component, Sink, OK};
/// use torsion_fmi::{config::FmuConfig, slave::{FmiVersion, Slave}};
/// let cfg = FmuConfig::new("Saturation", Default::default(), vec![]);
/// let slave = Slave::new(FmiVersion::Fmi3, "s", &cfg.guid.clone(), cfg, None, false).unwrap();
/// // SAFETY: no logger, so `env` is never passed to one.
/// let c = unsafe { Component::new(c"s".into(), Sink::Fmi3(None), std::ptr::null_mut(), slave) };
/// c.log(OK, "logAll", "dropped: no logger");
/// let cats = [c"logAll".as_ptr(), c"logStatusError".as_ptr()];
/// // SAFETY: NUL-terminated literals.
/// assert!(unsafe { check_categories("f", &cats) }.is_ok());
/// ```
#[cfg(doctest)]
pub struct SafeCodeCannotReachImporterPointers;

/// The message of a caught panic payload (`&str` or `String`, else `"unknown panic"`).
pub fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// Register a new instance; the returned pointer is what the importer gets.
pub fn register(comp: Component) -> *mut c_void {
    let api = comp.slave.api;
    let p = Box::into_raw(Box::new(comp));
    let mut live = registry(&LIVE);
    live.insert(p as usize, api);
    recent_slot(p as usize).store(tagged(p as usize, api), Ordering::Release);
    drop(live);
    p as *mut c_void
}

/// The component behind `c`, if this library created it with the function set of `api` and has not freed it.
///
/// # Safety
/// `c` is any pointer; it is dereferenced only if registered.
pub unsafe fn component<'a>(c: *mut c_void, func: &str, api: FmiVersion) -> Option<&'a mut Component> {
    let created = if c.is_null() { None } else { lookup(c as usize) };
    match created {
        Some(a) if a == api => {
            // SAFETY: registered pointers come from Box::into_raw in `register` and are removed before freeing.
            Some(&mut *(c as *mut Component))
        }
        Some(a) => {
            eprintln!(
                "torsion-fmi: {func}: the instance {c:p} was created by the FMI {} functions, not by FMI {}",
                a.label(),
                api.label()
            );
            None
        }
        None => {
            eprintln!("torsion-fmi: {func}: invalid instance {c:p} (null, already freed, or not created by this FMU)");
            None
        }
    }
}

/// The FMI version that created the registered instance `c` (`None`: not registered): from
/// [`RECENT`] without a lock, else from [`LIVE`] (and then kept in [`RECENT`]).
#[inline]
fn lookup(c: usize) -> Option<FmiVersion> {
    let r = recent_slot(c).load(Ordering::Acquire);
    if r & !1 == c && c != 0 {
        return Some(if r & 1 == 1 { FmiVersion::Fmi3 } else { FmiVersion::Fmi2 });
    }
    lookup_locked(c)
}

#[cold]
#[inline(never)]
fn lookup_locked(c: usize) -> Option<FmiVersion> {
    let live = registry(&LIVE);
    let api = live.get(&c).copied();
    if let Some(a) = api {
        recent_slot(c).store(tagged(c, a), Ordering::Release);
    }
    api
}

/// Check the instance and the state mask, run `f` with panics caught, log and enter `Error` on failure.
///
/// # Safety
/// `c` is any pointer (checked by [`component`]); FMI forbids concurrent calls on one instance.
pub unsafe fn call(
    c: *mut c_void,
    func: &'static str,
    api: FmiVersion,
    m: u32,
    f: impl FnOnce(&mut Component) -> Result<Status, String>,
) -> Status {
    let Some(comp) = component(c, func, api) else { return ERROR };
    let comp: *mut Component = comp;
    let r = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: `comp` is a live component (checked above); FMI forbids concurrent calls on one instance.
        let comp = unsafe { &mut *comp };
        comp.slave.check(func, m)?;
        if comp.slave.logging_on {
            let s = &comp.slave;
            comp.log(OK, "logAll", &format!("{func} (state {}, t = {})", s.state.label(api), s.inst.time()));
        }
        f(comp)
    }));
    // SAFETY: as above; the closure has returned, so no other reference is alive.
    let comp = &mut *comp;
    match r {
        Ok(Ok(status)) => status,
        Ok(Err(msg)) => {
            comp.slave.state = State::Error;
            comp.log(ERROR, "logStatusError", &msg);
            ERROR
        }
        Err(p) => {
            comp.slave.state = State::Error;
            comp.log(
                ERROR,
                "logStatusError",
                &format!(
                    "{func}: internal panic: {}; the instance is now in the Error state (reset or free it)",
                    panic_text(p.as_ref())
                ),
            );
            ERROR
        }
    }
}

/// Free an instance and the FMU states it owns (no-op for null; a foreign pointer is reported on stderr).
///
/// # Safety
/// `c` is any pointer (checked by [`component`]).
pub unsafe fn free_instance(c: *mut c_void, func: &str, api: FmiVersion) {
    if c.is_null() || component(c, func, api).is_none() {
        return;
    }
    {
        let mut live = registry(&LIVE);
        if let Some(api) = live.remove(&(c as usize)) {
            let _ = recent_slot(c as usize).compare_exchange(
                tagged(c as usize, api),
                0,
                Ordering::AcqRel,
                Ordering::Relaxed,
            );
        }
    }
    let owned: Vec<usize> = {
        let mut st = registry(&STATES);
        let mine: Vec<usize> = st.iter().filter(|(_, &o)| o == c as usize).map(|(&s, _)| s).collect();
        for s in &mine {
            st.remove(s);
        }
        mine
    };
    // SAFETY: the pointers came from Box::into_raw and have just been unregistered.
    let b = Box::from_raw(c as *mut Component);
    let states: Vec<Box<SavedState>> = owned.into_iter().map(|s| Box::from_raw(s as *mut SavedState)).collect();
    let _ = catch_unwind(AssertUnwindSafe(move || {
        drop(states);
        drop(b)
    }));
}

/// Numbers of live instances and FMU states of this library (for leak tests).
pub fn live_counts() -> (usize, usize) {
    (registry(&LIVE).len(), registry(&STATES).len())
}

/// FMU states owned by the instance `c` (for leak tests).
pub fn states_owned_by(c: *const c_void) -> usize {
    registry(&STATES).values().filter(|&&o| o == c as usize).count()
}

/// `(pointer, n)` as a slice after null, alignment and size checks (`n == 0`: empty, any pointer).
///
/// # Safety
/// A non-null `p` must point to `n` readable elements (the FMI contract).
#[inline]
pub unsafe fn slice_in<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    check_ptr(p, n, what)?;
    // SAFETY: non-null, aligned, and the importer announces `n` elements (FMI contract).
    Ok(std::slice::from_raw_parts(p, n))
}

/// As [`slice_in`], writable.
///
/// # Safety
/// A non-null `p` must point to `n` writable elements owned by the importer for the call.
#[inline]
pub unsafe fn slice_out<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    check_ptr(p, n, what)?;
    // SAFETY: as slice_in; the importer owns the buffer for the duration of the call.
    Ok(std::slice::from_raw_parts_mut(p, n))
}

#[inline]
fn check_ptr<T>(p: *const T, n: usize, what: &str) -> Result<(), String> {
    if p.is_null() || !p.is_aligned() || n > MAX_LEN {
        return Err(bad_ptr(p as *const c_void, p.is_aligned(), n, what));
    }
    Ok(())
}

#[cold]
#[inline(never)]
fn bad_ptr(p: *const c_void, aligned: bool, n: usize, what: &str) -> String {
    if p.is_null() {
        format!("{what} is a null pointer but {n} elements were announced")
    } else if !aligned {
        format!("{what} = {p:p} is not aligned for its element type")
    } else {
        format!("{what}: {n} elements announced, more than the {MAX_LEN} this FMU accepts")
    }
}

/// A C string (`None` for null).
///
/// # Safety
/// A non-null `p` must be NUL-terminated (the FMI contract).
pub unsafe fn opt_str(p: *const c_char) -> Option<String> {
    // SAFETY: FMI strings are NUL-terminated C strings.
    (!p.is_null()).then(|| CStr::from_ptr(p).to_string_lossy().into_owned())
}

/// Check that every category is one of `modelDescription.xml` (`logStatusError`, `logAll`).
///
/// # Safety
/// Each pointer of `cats` is null (refused) or a NUL-terminated string.
pub unsafe fn check_categories(func: &str, cats: &[*const c_char]) -> Result<(), String> {
    for &p in cats {
        // SAFETY: `p` is null or NUL-terminated (the contract above).
        let name = unsafe { opt_str(p) }.ok_or_else(|| format!("{func}: a category is a null pointer"))?;
        if name != "logStatusError" && name != "logAll" {
            return Err(format!("{func}: unknown log category '{name}' (known: logStatusError, logAll)"));
        }
    }
    Ok(())
}

// ───────────────────────── FMU states ─────────────────────────

/// The saved state behind `s`, if this library created it and has not freed it, for
/// reading (`SetFMUstate`, serialization: several instances may read one state).
///
/// # Safety
/// `s` is any pointer; it is dereferenced only if registered.
pub unsafe fn saved<'a>(s: *mut c_void) -> Result<&'a SavedState, String> {
    check_saved(s)?;
    // SAFETY: registered pointers come from Box::into_raw below and are removed before freeing.
    Ok(&*(s as *const SavedState))
}

/// As [`saved`], for overwriting the state (`GetFMUstate` into an existing state).
///
/// # Safety
/// As [`saved`]; the importer does not use the state in another call at the same time
/// (FMI: a state is passed to one call at a time).
unsafe fn saved_mut<'a>(s: *mut c_void) -> Result<&'a mut SavedState, String> {
    check_saved(s)?;
    // SAFETY: as in `saved`; exclusive by the caller's contract.
    Ok(&mut *(s as *mut SavedState))
}

fn check_saved(s: *mut c_void) -> Result<(), String> {
    if s.is_null() || !registry(&STATES).contains_key(&(s as usize)) {
        return Err(format!("FMU state {s:p} is null, already freed, or not created by this FMU"));
    }
    Ok(())
}

/// Store `s` in the importer's slot: a new state owned by `owner` if the slot is null, else overwrite it.
///
/// # Safety
/// `slot` is checked by [`slice_out`]; a non-null `*slot` must be a registered state (checked).
pub unsafe fn store_state(owner: &Component, slot: *mut *mut c_void, s: SavedState) -> Result<(), String> {
    let slot = slice_out(slot, 1, "FMUstate")?;
    if slot[0].is_null() {
        let p = Box::into_raw(Box::new(s)) as *mut c_void;
        registry(&STATES).insert(p as usize, owner as *const Component as usize);
        slot[0] = p;
    } else {
        *saved_mut(slot[0])? = s;
    }
    Ok(())
}

/// `GetFMUstate`.
///
/// # Safety
/// As [`store_state`].
pub unsafe fn get_state(comp: &mut Component, slot: *mut *mut c_void) -> Result<Status, String> {
    let s = comp.slave.save()?;
    store_state(comp, slot, s).map(|_| OK)
}

/// `SetFMUstate`.
///
/// # Safety
/// `state` is any pointer (checked by [`saved`]).
pub unsafe fn set_state(func: &str, comp: &mut Component, state: *mut c_void) -> Result<Status, String> {
    let s = saved(state).map_err(|e| format!("{func}: {e}"))?.clone();
    comp.slave.restore(&s).map(|_| OK).map_err(|e| format!("{func}: {e}"))
}

/// `FreeFMUstate`: frees `*slot` (null: nothing) and sets it to null.
///
/// # Safety
/// `slot` is checked by [`slice_out`], `*slot` by the registry.
pub unsafe fn free_state(slot: *mut *mut c_void) -> Result<Status, String> {
    let slot = slice_out(slot, 1, "FMUstate")?;
    if slot[0].is_null() {
        return Ok(OK);
    }
    saved(slot[0])?;
    registry(&STATES).remove(&(slot[0] as usize));
    // SAFETY: from Box::into_raw in store_state, just unregistered.
    drop(Box::from_raw(slot[0] as *mut SavedState));
    slot[0] = std::ptr::null_mut();
    Ok(OK)
}

/// `SerializedFMUstateSize`.
///
/// # Safety
/// `state` checked by the registry, `size` by [`slice_out`].
pub unsafe fn state_size(state: *mut c_void, size: *mut usize) -> Result<Status, String> {
    let n = saved(state)?.to_bytes().len();
    slice_out(size, 1, "size")?[0] = n;
    Ok(OK)
}

/// `SerializeFMUstate`: the bytes, padded with spaces to `size`.
///
/// # Safety
/// `state` checked by the registry, `bytes` by [`slice_out`].
pub unsafe fn serialize_state(func: &str, state: *mut c_void, bytes: *mut u8, size: usize) -> Result<Status, String> {
    let data = saved(state)?.to_bytes();
    if size < data.len() {
        return Err(format!("{func}: buffer of {size} bytes, {} needed (the SerializedFMUstateSize)", data.len()));
    }
    let out = slice_out(bytes, size, "serializedState")?;
    out[..data.len()].copy_from_slice(&data);
    out[data.len()..].fill(b' ');
    Ok(OK)
}

/// `DeSerializeFMUstate`: parse, check against this instance, store in `slot`.
///
/// # Safety
/// `bytes` and `slot` are checked by [`slice_in`] / [`store_state`].
pub unsafe fn deserialize_state(
    func: &str,
    comp: &mut Component,
    bytes: *const u8,
    size: usize,
    slot: *mut *mut c_void,
) -> Result<Status, String> {
    let data = slice_in(bytes, size, "serializedState")?;
    slice_out(slot, 1, "FMUstate")?;
    let s = SavedState::from_bytes(data.trim_ascii_end()).map_err(|e| format!("{func}: {e}"))?;
    comp.slave.check_state(&s).map_err(|e| format!("{func}: {e}"))?;
    store_state(comp, slot, s).map(|_| OK)
}
