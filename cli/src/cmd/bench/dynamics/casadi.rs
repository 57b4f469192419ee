//! `biped bench dynamics --casadi LIB` (the `casadi` feature): the same model derived
//! independently in CasADi and emitted as C (`bench/casadi/generate.py`), loaded at run time. Its
//! q̈ and Jacobians are first checked against ours, then both are timed over the same states with
//! the same loop, in alternating rounds, so that the load of a shared machine weighs on both
//! alike.

use super::super::median_ns;
use super::State;
use anyhow::{bail, Context, Result};
use biped_dynamics::dynamics::{forward_dynamics, forward_dynamics_jacobian};
use biped_dynamics::DefaultModel as M;
use serde_json::{json, Value};
use std::path::PathBuf;

/// The side-by-side figures of `--casadi`.
pub struct SideBySide {
    library: PathBuf,
    /// Our q̈, ns per call, measured interleaved with CasADi's.
    pub fd: f64,
    /// Our q̈ with its Jacobians, ns per call, measured interleaved with CasADi's.
    pub jac: f64,
    casadi_fd: f64,
    casadi_jac: f64,
    max_rel_diff: f64,
}

/// Largest deviation between our q̈, ∂q̈/∂x, ∂q̈/∂u and CasADi's over the states, each relative
/// to the largest entry (in magnitude) of the same output at the same state.
const MAX_REL_DIFF: f64 = 1e-8;

/// Loads CasADi's library at `path`, checks its q̈ and Jacobians against ours on `xs` and times
/// both sides over them in `rounds` alternating rounds.
pub fn side_by_side(path: PathBuf, xs: &[State], rounds: usize) -> Result<SideBySide> {
    let lib = ffi::Library::open(&path)?;
    let mut fd = lib.function("fd", &[(6, 1), (2, 1)], &[(3, 1)])?;
    let mut jac = lib.function("fd_jac", &[(6, 1), (2, 1)], &[(3, 1), (3, 6), (3, 2)])?;
    // CasADi's inputs, x = (q, q̇) then u, packed once outside the timed loops.
    let cx: Vec<[f64; 8]> = xs
        .iter()
        .map(|(q, dq, u)| [q[0], q[1], q[2], dq[0], dq[1], dq[2], u[0], u[1]])
        .collect();

    let mut worst: f64 = 0.0;
    let mut note = |what: &str, k: usize, ours: &[f64], theirs: &[f64]| -> Result<()> {
        let scale = ours
            .iter()
            .chain(theirs)
            .fold(f64::MIN_POSITIVE, |a, v| a.max(v.abs()));
        let d = ours
            .iter()
            .zip(theirs)
            .fold(0.0_f64, |a, (x, y)| a.max((x - y).abs()))
            / scale;
        if !d.is_finite() || ours.iter().chain(theirs).any(|v| !v.is_finite()) {
            bail!("{what} of state {k} is not finite: ours {ours:?}, CasADi's {theirs:?}");
        }
        worst = worst.max(d);
        Ok(())
    };
    for (k, ((q, dq, u), c)) in xs.iter().zip(&cx).enumerate() {
        let ours = forward_dynamics_jacobian::<M>(q, dq, u);
        let ddq = forward_dynamics::<M>(q, dq, u);
        fd.call(c)
            .with_context(|| format!("CasADi fd at state {k}"))?;
        note("q̈ (fd)", k, ddq.as_slice(), fd.output(0))?;
        jac.call(c)
            .with_context(|| format!("CasADi fd_jac at state {k}"))?;
        note("q̈ (fd_jac)", k, ours.ddq.as_slice(), jac.output(0))?;
        // Both column-major: nalgebra's storage and CasADi's dense outputs.
        note("∂q̈/∂x", k, ours.ddq_dx.as_slice(), jac.output(1))?;
        note("∂q̈/∂u", k, ours.ddq_du.as_slice(), jac.output(2))?;
    }
    if worst > MAX_REL_DIFF {
        bail!(
            "CasADi's dynamics in {} disagree with ours: max relative difference {worst:.3e} > {MAX_REL_DIFF:e} \
             (a different model file, or an error in one of the two derivations)",
            path.display()
        );
    }

    // Warm up both.
    for _ in 0..rounds.min(5) {
        median_ns(1, xs, |(q, dq, u)| forward_dynamics_jacobian::<M>(q, dq, u));
        median_ns(1, &cx, |c| jac.call_unchecked(c));
    }
    // One sample per round and per side, through the same loop (`median_ns` of one round),
    // alternating which side goes first; the medians are taken over the rounds.
    let interleaved = |ours: &mut dyn FnMut() -> f64, theirs: &mut dyn FnMut() -> f64| {
        let (mut a, mut b) = (Vec::with_capacity(rounds), Vec::with_capacity(rounds));
        for r in 0..rounds {
            if r % 2 == 0 {
                a.push(ours());
                b.push(theirs());
            } else {
                b.push(theirs());
                a.push(ours());
            }
        }
        (median(a), median(b))
    };
    let (ours_fd, casadi_fd) = {
        let mut ours = || median_ns(1, xs, |(q, dq, u)| forward_dynamics::<M>(q, dq, u));
        let mut theirs = || median_ns(1, &cx, |c| fd.call_unchecked(c));
        interleaved(&mut ours, &mut theirs)
    };
    let (ours_jac, casadi_jac) = {
        let mut ours = || median_ns(1, xs, |(q, dq, u)| forward_dynamics_jacobian::<M>(q, dq, u));
        let mut theirs = || median_ns(1, &cx, |c| jac.call_unchecked(c));
        interleaved(&mut ours, &mut theirs)
    };
    if fd.failures + jac.failures > 0 {
        bail!("CasADi's functions returned an error status during the timed loops");
    }
    Ok(SideBySide {
        library: path,
        fd: ours_fd,
        jac: ours_jac,
        casadi_fd,
        casadi_jac,
        max_rel_diff: worst,
    })
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

impl SideBySide {
    /// The report's JSON `j` with CasADi's figures and the ratios added.
    pub fn add_to(&self, mut j: Value) -> Value {
        let o = j.as_object_mut().expect("a JSON object");
        o.insert(
            "casadi_library".into(),
            json!(self.library.display().to_string()),
        );
        o.insert("casadi_forward_dynamics_ns".into(), json!(self.casadi_fd));
        o.insert(
            "casadi_forward_dynamics_jacobian_ns".into(),
            json!(self.casadi_jac),
        );
        o.insert(
            "ratio_forward_dynamics".into(),
            json!(self.fd / self.casadi_fd),
        );
        o.insert(
            "ratio_forward_dynamics_jacobian".into(),
            json!(self.jac / self.casadi_jac),
        );
        o.insert("casadi_max_rel_diff".into(), json!(self.max_rel_diff));
        j
    }

    /// CasADi's figures and the ratios, as the text report's last lines.
    pub fn print(&self) -> Result<()> {
        outln!(
            "CasADi's generated C, {} (same states, alternating rounds):",
            self.library.display()
        )?;
        outln!(
            "  forward dynamics q̈               {:8.2}   ours / CasADi {:.3}",
            self.casadi_fd,
            self.fd / self.casadi_fd
        )?;
        outln!(
            "  q̈ with ∂q̈/∂x and ∂q̈/∂u           {:8.2}   ours / CasADi {:.3}",
            self.casadi_jac,
            self.jac / self.casadi_jac
        )?;
        outln!(
            "  max relative difference to ours  {:8.2e}",
            self.max_rel_diff
        )?;
        Ok(())
    }
}

/// CasADi's generated C API (`CodeGenerator` output), resolved at run time with libloading:
/// `int NAME(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem)`
/// with `NAME_work`, `NAME_n_in`/`_n_out`, `NAME_sparsity_in`/`_out`, `NAME_checkout`/`_release`
/// and `NAME_incref`/`_decref`; `casadi_real` is `double` and `casadi_int` `long long`.
mod ffi {
    use anyhow::{bail, ensure, Context, Result};
    use std::ffi::c_int;
    use std::path::{Path, PathBuf};

    type Int = i64;
    type Eval = unsafe extern "C" fn(
        *const *const f64,
        *const *mut f64,
        *mut Int,
        *mut f64,
        c_int,
    ) -> c_int;
    type Work = unsafe extern "C" fn(*mut Int, *mut Int, *mut Int, *mut Int) -> c_int;
    type Count = unsafe extern "C" fn() -> Int;
    type Sparsity = unsafe extern "C" fn(Int) -> *const Int;
    type Checkout = unsafe extern "C" fn() -> c_int;
    type Release = unsafe extern "C" fn(c_int);
    type Refcount = unsafe extern "C" fn();

    pub struct Library {
        lib: libloading::Library,
        path: PathBuf,
    }

    impl Library {
        pub fn open(path: &Path) -> Result<Self> {
            ensure!(
                path.is_file(),
                "CasADi library {} does not exist (build it with bench/casadi/run.sh)",
                path.display()
            );
            // dlopen searches the library path for a name without a slash: pass it one.
            let abs = path
                .canonicalize()
                .with_context(|| format!("CasADi library {}", path.display()))?;
            // SAFETY: loading runs the library's initialisers; CasADi's generated C has none.
            let lib = unsafe { libloading::Library::new(&abs) }
                .with_context(|| format!("cannot load CasADi library {}", path.display()))?;
            Ok(Self {
                lib,
                path: path.to_owned(),
            })
        }

        fn symbol<T: Copy>(&self, name: &str) -> Result<T> {
            // SAFETY: the caller names a symbol of CasADi's generated API with its C type.
            let s = unsafe { self.lib.get::<T>(name.as_bytes()) }.with_context(|| {
                format!(
                    "CasADi library {} has no symbol `{name}`",
                    self.path.display()
                )
            })?;
            Ok(*s)
        }

        /// The generated function `name`, checked to take dense inputs and give dense outputs
        /// of the given (rows, columns), with its work arrays allocated once.
        pub fn function<'l>(
            &'l self,
            name: &str,
            ins: &[(Int, Int)],
            outs: &[(Int, Int)],
        ) -> Result<Function<'l>> {
            let p = self.path.display();
            let eval: Eval = self.symbol(name)?;
            let work: Work = self.symbol(&format!("{name}_work"))?;
            let n_in: Count = self.symbol(&format!("{name}_n_in"))?;
            let n_out: Count = self.symbol(&format!("{name}_n_out"))?;
            let sp_in: Sparsity = self.symbol(&format!("{name}_sparsity_in"))?;
            let sp_out: Sparsity = self.symbol(&format!("{name}_sparsity_out"))?;
            let checkout: Checkout = self.symbol(&format!("{name}_checkout"))?;
            let release: Release = self.symbol(&format!("{name}_release"))?;
            let incref: Refcount = self.symbol(&format!("{name}_incref"))?;
            let decref: Refcount = self.symbol(&format!("{name}_decref"))?;
            // SAFETY (all calls below): C functions of the generated API, called as documented.
            let (ni, no) = unsafe { (n_in(), n_out()) };
            ensure!(
                ni == ins.len() as Int && no == outs.len() as Int,
                "`{name}` in {p} has {ni} inputs and {no} outputs, expected {} and {}",
                ins.len(),
                outs.len()
            );
            let check = |kind: &str, i: usize, sp: *const Int, (r, c): (Int, Int)| -> Result<()> {
                ensure!(!sp.is_null(), "`{name}` in {p}: no sparsity for {kind} {i}");
                // Compressed column storage [rows, cols, colind…, row…]; a dense pattern is
                // stored as [rows, cols, 1] (colind[0] of a real pattern is 0).
                let h = unsafe { std::slice::from_raw_parts(sp, 3) };
                ensure!(
                    h[0] == r && h[1] == c,
                    "`{name}` in {p}: {kind} {i} is {}×{}, expected {r}×{c}",
                    h[0],
                    h[1]
                );
                ensure!(
                    h[2] == 1,
                    "`{name}` in {p}: {kind} {i} is sparse; generate it dense (ca.densify)"
                );
                Ok(())
            };
            for (i, &d) in ins.iter().enumerate() {
                check("input", i, unsafe { sp_in(i as Int) }, d)?;
            }
            for (i, &d) in outs.iter().enumerate() {
                check("output", i, unsafe { sp_out(i as Int) }, d)?;
            }
            let (mut sz_arg, mut sz_res, mut sz_iw, mut sz_w) = (0, 0, 0, 0);
            if unsafe { work(&mut sz_arg, &mut sz_res, &mut sz_iw, &mut sz_w) } != 0 {
                bail!("`{name}_work` in {p} failed");
            }
            let mut offsets = vec![0];
            for (r, c) in outs {
                offsets.push(offsets.last().unwrap() + (r * c) as usize);
            }
            let mut out = vec![0.0; *offsets.last().unwrap()];
            let res: Vec<*mut f64> = (0..(sz_res as usize).max(outs.len()))
                .map(|i| {
                    if i < outs.len() {
                        out[offsets[i]..].as_mut_ptr()
                    } else {
                        std::ptr::null_mut()
                    }
                })
                .collect();
            unsafe { incref() };
            let mem = unsafe { checkout() };
            if mem < 0 {
                unsafe { decref() };
                bail!("`{name}_checkout` in {p} failed");
            }
            Ok(Function {
                eval,
                arg: vec![std::ptr::null(); (sz_arg as usize).max(ins.len())],
                res,
                iw: vec![0; sz_iw as usize],
                w: vec![0.0; sz_w as usize],
                mem,
                out,
                offsets,
                release,
                decref,
                failures: 0,
                _lib: std::marker::PhantomData,
            })
        }
    }

    /// One generated function with its argument pointers, work arrays and output buffer.
    pub struct Function<'l> {
        eval: Eval,
        arg: Vec<*const f64>,
        res: Vec<*mut f64>,
        iw: Vec<Int>,
        w: Vec<f64>,
        mem: c_int,
        out: Vec<f64>,
        offsets: Vec<usize>,
        release: Release,
        decref: Refcount,
        /// Calls of [`Function::call_unchecked`] that returned a non-zero status.
        pub failures: usize,
        _lib: std::marker::PhantomData<&'l Library>,
    }

    impl Function<'_> {
        /// Evaluates at x = c[0..6], u = c[6..8] into the output buffer; returns the status
        /// (0 on success) and counts failures.
        #[inline]
        pub fn call_unchecked(&mut self, c: &[f64; 8]) -> c_int {
            self.arg[0] = c.as_ptr();
            self.arg[1] = c[6..].as_ptr();
            // SAFETY: arg, res, iw and w have the sizes `_work` asked for; the inputs and
            // outputs the sizes their sparsity patterns give.
            let s = unsafe {
                (self.eval)(
                    self.arg.as_ptr(),
                    self.res.as_ptr(),
                    self.iw.as_mut_ptr(),
                    self.w.as_mut_ptr(),
                    self.mem,
                )
            };
            self.failures += (s != 0) as usize;
            s
        }

        pub fn call(&mut self, c: &[f64; 8]) -> Result<()> {
            match self.call_unchecked(c) {
                0 => Ok(()),
                s => bail!("returned status {s}"),
            }
        }

        /// Output `i` of the last call, dense column-major.
        pub fn output(&self, i: usize) -> &[f64] {
            &self.out[self.offsets[i]..self.offsets[i + 1]]
        }
    }

    impl Drop for Function<'_> {
        fn drop(&mut self) {
            // SAFETY: the memory was checked out in `Library::function`; the library outlives `self`.
            unsafe {
                (self.release)(self.mem);
                (self.decref)();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::ffi::Library;
    use std::path::Path;

    #[test]
    fn a_missing_casadi_library_is_named_in_the_error() {
        let p = Path::new("/nonexistent/libbiped_casadi.so");
        let e = Library::open(p).err().expect("no library there");
        let msg = format!("{e:#}");
        assert!(
            msg.contains("/nonexistent/libbiped_casadi.so") && msg.contains("does not exist"),
            "{msg}"
        );
    }

    #[test]
    fn a_file_that_is_not_a_library_is_named_in_the_error() {
        let f = std::env::temp_dir().join(format!("not-a-casadi-lib-{}.so", std::process::id()));
        std::fs::write(&f, b"not a shared object").unwrap();
        let e = Library::open(&f).err().expect("not loadable");
        std::fs::remove_file(&f).unwrap();
        let msg = format!("{e:#}");
        assert!(
            msg.contains("cannot load CasADi library") && msg.contains(&*f.to_string_lossy()),
            "{msg}"
        );
    }
}
