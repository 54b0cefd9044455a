//! The two-phase step ([`Block::post_step`], [`Block::finish_step`]): the master posts the
//! steps of every active instance of a base step before it finishes any, the numbers are
//! those of the one-call `do_step`, and the error is the first in instance order with the
//! posted steps before it finished.

use super::*;

/// Events of all `Posted` blocks of a test, in order: `("post" | "finish", instance, t)`.
type Events = Arc<Mutex<Vec<(&'static str, String, f64)>>>;

/// A block whose step runs "elsewhere", as an isolated FMU's does: `post_step` copies the
/// value vector and returns `Ok(true)`, `finish_step` runs the inner block's `do_step` on the
/// copy and writes it back. It records whether the master changed the value vector between
/// the two, and may end the simulation from `finish_step` at `end_at`.
struct Posted {
    inner: Box<dyn Block>,
    name: String,
    events: Events,
    copy: Vec<f64>,
    step: Option<(f64, f64)>,
    end_at: Option<f64>,
}

impl Block for Posted {
    fn spec(&self) -> &BlockSpec {
        self.inner.spec()
    }
    fn configure(&mut self, v: &[f64]) -> Result<(), BlockError> {
        self.inner.configure(v)
    }
    fn initialize(&mut self, t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.inner.initialize(t0, v)
    }
    fn evaluate(&mut self, t: f64, v: &mut [f64]) -> Result<(), BlockError> {
        assert!(self.step.is_none(), "{}: evaluate between post and finish", self.name);
        self.inner.evaluate(t, v)
    }
    fn do_step(&mut self, t: f64, h: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.inner.do_step(t, h, v)
    }
    fn post_step(&mut self, t: f64, h: f64, v: &mut [f64]) -> Result<bool, BlockError> {
        assert!(self.step.is_none(), "{}: posted twice", self.name);
        self.events.lock().unwrap().push(("post", self.name.clone(), t));
        self.copy = v.to_vec();
        self.step = Some((t, h));
        Ok(true)
    }
    fn finish_step(&mut self, v: &mut [f64]) -> Result<(), BlockError> {
        let (t, h) = self.step.take().expect("finish without post");
        self.events.lock().unwrap().push(("finish", self.name.clone(), t));
        assert_eq!(bits(v), bits(&self.copy), "{}: the master changed the values between post and finish", self.name);
        let r = self.inner.do_step(t, h, &mut self.copy);
        v.copy_from_slice(&self.copy);
        r?;
        match self.end_at {
            Some(te) if t + h >= te - 1e-12 => Err(BlockError::Terminated { t: t + h, reason: "end_at".into() }),
            _ => Ok(()),
        }
    }
    fn sample_time(&self) -> Option<f64> {
        self.inner.sample_time()
    }
    fn state(&mut self, out: &mut Vec<f64>) -> Result<(), BlockError> {
        self.inner.state(out)
    }
    fn set_state(&mut self, s: &[f64]) -> Result<(), BlockError> {
        self.inner.set_state(s)
    }
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// An instance of `inner` named `name`, wrapped in [`Posted`] when `events` is given.
fn make(name: &str, inner: Box<dyn Block>, events: Option<&Events>, end_at: Option<f64>) -> Instance {
    match events {
        None => Instance::new(name, inner),
        Some(e) => Instance::new(
            name,
            Box::new(Posted { inner, name: name.into(), events: e.clone(), copy: Vec::new(), step: None, end_at }),
        ),
    }
}

/// `src (ramp) → p (sampled every 3 h) → x (∫)`, `src → g (gain) → y (∫)`, `b` (Bad, fails at
/// its `fail_at`-th step): each of `src, p, x, y, b` posted when its letter is in `post`.
fn system(post: &str, events: &Events, fail_at: f64) -> (System, Handle<Recorder>) {
    let ev = |n: &str| post.contains(n).then_some(events);
    let h = 0.01;
    let mut src = make("src", Box::new(Ramp), ev("src"), None);
    src.set("a", 2.0).unwrap();
    src.set("b", 0.5).unwrap();
    let log = Log::default();
    let mut p = make("p", Box::new(Probe { ts: 0.0, z: 0.0, n: 0.0, log }), ev("p"), None);
    p.set("Ts", 3.0 * h).unwrap();
    let mut b = make("b", Box::new(Bad { n: 0.0 }), ev("b"), None);
    b.set("n_bad", 1e9).unwrap();
    b.set("fail_at", fail_at).unwrap();
    let insts = vec![
        src,
        p,
        make("x", Box::new(Integ { x: 0.0 }), ev("x"), None),
        gain("g", 3.0),
        make("y", Box::new(Integ { x: 0.0 }), ev("y"), None),
        b,
    ];
    let conns = [("src.y", "p.u"), ("p.y", "x.u"), ("src.y", "g.u"), ("g.y", "y.u")];
    let mut bld = builder(insts, &conns);
    let rec = ["src.y", "p.y", "p.z", "x.x", "y.x", "b.y"].iter().fold(Recorder::new(), |r, v| r.record(v, v));
    let rec = bld.observe(rec);
    (bld.build(h, 0.0).unwrap(), rec)
}

fn series(sys: &System, rec: Handle<Recorder>) -> Vec<Vec<u64>> {
    let r = sys.observer(rec).unwrap();
    ["src.y", "p.y", "p.z", "x.x", "y.x", "b.y"].iter().map(|v| bits(r.series(v).unwrap())).collect()
}

#[test]
fn posted_steps_give_the_numbers_of_do_step_and_all_posts_come_first() {
    let none = Events::default();
    let (mut reference, rec) = system("", &none, 0.0);
    reference.run_steps(20).unwrap();
    let want = series(&reference, rec);
    for post in ["src p x y b", "p y", "src b", "x"] {
        let events = Events::default();
        let (mut sys, rec) = system(post, &events, 0.0);
        sys.run_steps(20).unwrap();
        assert_eq!(series(&sys, rec), want, "posting {post}: the same bits as do_step");
        assert_eq!(sys.time(), reference.time());
        // Per base step: every active posted instance posts, then all finish, in instance order.
        let ev = events.lock().unwrap().clone();
        let order = ["src", "p", "x", "y", "b"];
        let mut i = 0;
        for k in 0..20u32 {
            let t = k as f64 * 0.01;
            let active: Vec<&str> =
                order.iter().copied().filter(|n| post.contains(n) && (*n != "p" || k % 3 == 0)).collect();
            for phase in ["post", "finish"] {
                for n in &active {
                    assert_eq!((ev[i].0, ev[i].1.as_str(), ev[i].2), (phase, *n, t), "posting {post}, k = {k}");
                    i += 1;
                }
            }
        }
        assert_eq!(i, ev.len());
    }
}

#[test]
fn a_failed_posted_step_is_the_error_of_its_instance_and_the_first_in_instance_order_wins() {
    // `b` (last) fails at its 4th step; `p, x, y` posted before it are finished: at t = 0.04.
    for post in ["p x y b", "p x y"] {
        let events = Events::default();
        let (mut sys, _) = system(post, &events, 4.0);
        let e = sys.run_steps(10).unwrap_err();
        assert!(matches!(&e, Error::Instance(torsion_core::Error::Block { instance, .. }) if instance == "b"), "{e}");
        assert!(e.to_string().contains("do_step number 4 refused"), "{e}");
        for n in ["x", "y"] {
            assert_eq!(sys.instance(n).unwrap().time(), 0.04, "posting {post}: {n} finished its step");
        }
        assert_eq!(sys.instance("b").unwrap().phase(), torsion_core::Phase::Failed);
        let ev = events.lock().unwrap();
        let posts = ev.iter().filter(|e| e.0 == "post").count();
        assert_eq!(posts, ev.len() - posts, "posting {post}: every post finished");
    }
    // A posted `x` failing comes before a native `b` failing in the same base step, although
    // `b` failed first in time (while posting).
    let events = Events::default();
    let mut bad_x = make("x", Box::new(Bad { n: 0.0 }), Some(&events), None);
    bad_x.set("fail_at", 2.0).unwrap();
    let mut bad_b = bad("b", 1e9);
    bad_b.set("fail_at", 2.0).unwrap();
    let mut sys = builder(vec![bad_x, bad_b], &[]).build(0.1, 0.0).unwrap();
    let e = sys.run_steps(5).unwrap_err();
    assert!(matches!(&e, Error::Instance(torsion_core::Error::Block { instance, .. }) if instance == "x"), "{e}");
}

#[test]
fn a_posted_step_may_end_the_simulation() {
    let events = Events::default();
    let end = make("end", Box::new(Integ { x: 0.0 }), Some(&events), Some(0.3));
    let mut sys = builder(vec![ramp("r", 1.0, 0.0), end], &[("r.y", "end.u")]).build(0.1, 0.0).unwrap();
    let r = sys.run_steps(10).unwrap();
    let e = r.ended.expect("ended");
    assert_eq!((e.instance.as_str(), e.step, e.reason.as_str()), ("end", 3, "end_at"));
    assert_eq!(sys.step_count(), 3);
    // x = ∫ r: forward Euler over r(0), r(0.1), r(0.2) with h = 0.1.
    assert!((sys.get("end.x").unwrap() - 0.1 * (0.0 + 0.1 + 0.2)).abs() < 1e-15);
}
