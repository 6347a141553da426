//! Golden data: Welch spectra and Student-t quantiles against scipy
//! (`tests/data/gen_sysid.py`).

use super::*;

/// SPEC §6: equal to scipy to 1e-10 relative.
const TOL_SCIPY: f64 = 1e-10;

fn golden_path(file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/golden_sysid")
        .join(file)
}

fn load<T: serde::de::DeserializeOwned>(file: &str) -> T {
    let path = golden_path(file);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (regenerate with `python tests/data/gen_sysid.py`)",
            path.display()
        )
    });
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[derive(Debug, Deserialize)]
struct WelchCase {
    name: String,
    fs: f64,
    nperseg: usize,
    noverlap: Option<usize>,
    nfft: Option<usize>,
    window: String,
    detrend: String,
    scaling: String,
    x: Vec<f64>,
    y: Vec<f64>,
    f: Vec<f64>,
    pxx: Vec<f64>,
    pyy: Vec<f64>,
    pxy_re: Vec<f64>,
    pxy_im: Vec<f64>,
    cxy: Vec<f64>,
}

#[derive(Debug, Deserialize)]
struct WelchGolden {
    cases: Vec<WelchCase>,
}

fn welch_golden() -> &'static WelchGolden {
    static G: OnceLock<WelchGolden> = OnceLock::new();
    G.get_or_init(|| load("welch.json"))
}

impl WelchCase {
    fn config(&self) -> Welch {
        let mut w = Welch::new(self.fs, self.nperseg);
        w.noverlap = self.noverlap;
        w.nfft = self.nfft;
        w.window = match self.window.as_str() {
            "hann" => Window::Hann,
            "boxcar" => Window::Boxcar,
            o => panic!("window {o}"),
        };
        w.detrend = match self.detrend.as_str() {
            "constant" => Detrend::Constant,
            "linear" => Detrend::Linear,
            "none" => Detrend::None,
            o => panic!("detrend {o}"),
        };
        w.scaling = match self.scaling.as_str() {
            "density" => Scaling::Density,
            "spectrum" => Scaling::Spectrum,
            o => panic!("scaling {o}"),
        };
        w
    }
}

/// Bins whose golden value is rounding noise: below `1e-12 · max|want|`.
/// (With a boxcar window and constant detrending, the DC bin of a
/// detrended segment is exactly zero in exact arithmetic and ~1e-31 in
/// floating point; its relative error, and the coherence there, mean
/// nothing.)
fn negligible(want: &[Complex<f64>]) -> Vec<bool> {
    let max = want.iter().map(|w| w.norm()).fold(0.0, f64::max);
    want.iter().map(|w| w.norm() < 1e-12 * max).collect()
}

/// Relative error against scipy: pointwise `|got_k − want_k| / |want_k|`
/// over the bins not `skip`ped, and the norm-wise `|got_k − want_k| /
/// max|want|` over the skipped ones (absolute where `want` is all zero, as
/// the DC frequency). NaN counts as infinite.
fn rel_err(got: &[Complex<f64>], want: &[Complex<f64>], skip: &[bool]) -> f64 {
    assert_eq!(got.len(), want.len(), "length");
    let max = want.iter().map(|w| w.norm()).fold(0.0, f64::max);
    got.iter()
        .zip(want)
        .zip(skip)
        .map(|((g, w), &skip)| {
            let d = (g - w).norm();
            let scale = if skip || w.norm() == 0.0 {
                max
            } else {
                w.norm()
            };
            let e = if scale == 0.0 { d } else { d / scale };
            if e.is_nan() {
                f64::INFINITY
            } else {
                e
            }
        })
        .fold(0.0, f64::max)
}

fn real(v: &[f64]) -> Vec<Complex<f64>> {
    v.iter().map(|&x| Complex::new(x, 0.0)).collect()
}

#[test]
fn welch_csd_coherence_equal_scipy() {
    let g = welch_golden();
    assert!(g.cases.len() >= 8);
    let mut worst: f64 = 0.0;
    for c in &g.cases {
        let cfg = c.config();
        let (f, pxy) = sysid::csd(&c.x, &c.y, &cfg).unwrap();
        let (f2, pxx) = sysid::welch(&c.x, &cfg).unwrap();
        let (_, pyy) = sysid::welch(&c.y, &cfg).unwrap();
        let (_, cxy) = sysid::coherence(&c.x, &c.y, &cfg).unwrap();
        let want_xy: Vec<Complex<f64>> = c
            .pxy_re
            .iter()
            .zip(&c.pxy_im)
            .map(|(&r, &i)| Complex::new(r, i))
            .collect();
        let (gxx, gyy) = (real(&c.pxx), real(&c.pyy));
        let (nxx, nyy) = (negligible(&gxx), negligible(&gyy));
        let none = vec![false; c.f.len()];
        // Coherence and H1 are 0/0 where an auto-spectrum is rounding noise.
        let undefined: Vec<bool> = nxx.iter().zip(&nyy).map(|(a, b)| *a || *b).collect();
        let n_undefined = undefined.iter().filter(|&&u| u).count();
        assert!(
            n_undefined <= 1,
            "{}: {n_undefined} negligible bins",
            c.name
        );
        let cohs: Vec<Complex<f64>> = c
            .cxy
            .iter()
            .zip(&undefined)
            .map(|(&v, &u)| Complex::new(if u { 0.0 } else { v }, 0.0))
            .collect();
        let zero_undefined = |v: &[f64]| -> Vec<Complex<f64>> {
            v.iter()
                .zip(&undefined)
                .map(|(&x, &u)| Complex::new(if u { 0.0 } else { x }, 0.0))
                .collect()
        };
        let errs = [
            ("f", rel_err(&real(&f), &real(&c.f), &none)),
            ("f(welch)", rel_err(&real(&f2), &real(&c.f), &none)),
            ("pxx", rel_err(&real(&pxx), &gxx, &nxx)),
            ("pyy", rel_err(&real(&pyy), &gyy, &nyy)),
            ("pxy", rel_err(&pxy, &want_xy, &negligible(&want_xy))),
            ("cxy", rel_err(&zero_undefined(&cxy), &cohs, &none)),
        ];
        // H1 and coherence of the FRF API are the same numbers.
        let frf = sysid::h1(&c.x, &c.y, &cfg).unwrap();
        let want_h: Vec<Complex<f64>> = want_xy
            .iter()
            .zip(&c.pxx)
            .map(|(xy, xx)| xy / *xx)
            .collect();
        let h_def: Vec<Complex<f64>> = frf
            .h
            .iter()
            .zip(&undefined)
            .map(|(&h, &u)| if u { Complex::new(0.0, 0.0) } else { h })
            .collect();
        let want_h: Vec<Complex<f64>> = want_h
            .iter()
            .zip(&undefined)
            .map(|(&h, &u)| if u { Complex::new(0.0, 0.0) } else { h })
            .collect();
        let e_h = rel_err(&h_def, &want_h, &none);
        let e_c = rel_err(&zero_undefined(&frf.coherence), &cohs, &none);
        println!(
            "{:<40} {}  h1 {e_h:.1e} frf.coh {e_c:.1e}",
            c.name,
            errs.iter()
                .map(|(n, e)| format!("{n} {e:.1e}"))
                .collect::<Vec<_>>()
                .join("  ")
        );
        for (n, e) in errs.iter().chain(&[("h1", e_h), ("frf.coh", e_c)]) {
            assert!(
                *e <= TOL_SCIPY,
                "{}: {n} pointwise relative error {e:e} > {TOL_SCIPY:e}",
                c.name
            );
            worst = worst.max(*e);
        }
    }
    println!("worst pointwise relative error against scipy: {worst:.2e}");
}

#[derive(Debug, Deserialize)]
struct TQuantile {
    p: f64,
    nu: f64,
    t: f64,
}

#[derive(Debug, Deserialize)]
struct TGolden {
    quantiles: Vec<TQuantile>,
}

#[test]
fn student_t_quantiles_equal_scipy() {
    let g: TGolden = load("t_quantile.json");
    for q in &g.quantiles {
        let got = sysid::stats::t_quantile(q.p, q.nu);
        let err = if q.t == 0.0 {
            got.abs()
        } else {
            (got / q.t - 1.0).abs()
        };
        assert!(err < 1e-10, "t({}, {}) = {got} vs {}", q.p, q.nu, q.t);
    }
}
