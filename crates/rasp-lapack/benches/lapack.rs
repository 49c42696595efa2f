//! Timing of the routines Clarabel calls per PSD block and iteration, at
//! block sizes 10, 50 and 200.

// criterion_group! defines an undocumented public function.
#![allow(missing_docs)]

use std::ffi::c_char;
use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rasp_lapack::{dgemm_, dgesdd_, dpotrf_, dsyevr_};

const SIZES: [usize; 3] = [10, 50, 200];

/// A random symmetric positive definite n x n matrix, column-major.
fn spd(n: usize) -> Vec<f64> {
    let mut r = ChaCha8Rng::seed_from_u64(n as u64);
    let b: Vec<f64> = (0..n * n).map(|_| r.gen_range(-1.0..1.0)).collect();
    let mut a = vec![0.0; n * n];
    for j in 0..n {
        for i in 0..n {
            a[i + j * n] = (0..n).map(|k| b[i + k * n] * b[j + k * n]).sum::<f64>();
        }
        a[j + j * n] += n as f64;
    }
    a
}

fn c(f: u8) -> c_char {
    f as c_char
}

fn bench(cr: &mut Criterion) {
    let mut g = cr.benchmark_group("lapack");
    for n in SIZES {
        let a = spd(n);
        let ni = n as i32;
        g.bench_with_input(BenchmarkId::new("dsyevr_N", n), &n, |bch, _| {
            let (mut w, mut m, mut info) = (vec![0.0; n], 0, 0);
            let mut work = vec![0.0; 26 * n];
            let mut iwork = vec![0; 10 * n];
            let mut isuppz = vec![0; 2 * n];
            let mut z = [0.0];
            bch.iter(|| {
                let mut a = a.clone();
                // SAFETY: arrays sized by LAPACK's rules for JOBZ = N.
                unsafe {
                    dsyevr_(
                        &c(b'N'),
                        &c(b'A'),
                        &c(b'U'),
                        &ni,
                        a.as_mut_ptr(),
                        &ni,
                        &0.0,
                        &0.0,
                        &0,
                        &0,
                        &-1.0,
                        &mut m,
                        w.as_mut_ptr(),
                        z.as_mut_ptr(),
                        &ni,
                        isuppz.as_mut_ptr(),
                        work.as_mut_ptr(),
                        &(26 * ni),
                        iwork.as_mut_ptr(),
                        &(10 * ni),
                        &mut info,
                    )
                };
                black_box(&w);
            })
        });
        g.bench_with_input(BenchmarkId::new("dpotrf_L", n), &n, |bch, _| {
            bch.iter(|| {
                let mut a = a.clone();
                let mut info = 0;
                // SAFETY: a holds n x n.
                unsafe { dpotrf_(&c(b'L'), &ni, a.as_mut_ptr(), &ni, &mut info) };
                black_box(&a);
            })
        });
        g.bench_with_input(BenchmarkId::new("dgesdd_S", n), &n, |bch, _| {
            let (mut s, mut u, mut vt) = (vec![0.0; n], vec![0.0; n * n], vec![0.0; n * n]);
            let lwork = 4 * ni * ni + 7 * ni;
            let mut work = vec![0.0; lwork as usize];
            let mut iwork = vec![0; 8 * n];
            bch.iter(|| {
                let mut a = a.clone();
                let mut info = 0;
                // SAFETY: arrays sized by LAPACK's rules for JOBZ = S.
                unsafe {
                    dgesdd_(
                        &c(b'S'),
                        &ni,
                        &ni,
                        a.as_mut_ptr(),
                        &ni,
                        s.as_mut_ptr(),
                        u.as_mut_ptr(),
                        &ni,
                        vt.as_mut_ptr(),
                        &ni,
                        work.as_mut_ptr(),
                        &lwork,
                        iwork.as_mut_ptr(),
                        &mut info,
                    )
                };
                black_box(&s);
            })
        });
        g.bench_with_input(BenchmarkId::new("dgemm_NT", n), &n, |bch, _| {
            let mut out = vec![0.0; n * n];
            bch.iter(|| {
                // SAFETY: every matrix is n x n.
                unsafe {
                    dgemm_(
                        &c(b'N'),
                        &c(b'T'),
                        &ni,
                        &ni,
                        &ni,
                        &1.0,
                        a.as_ptr(),
                        &ni,
                        a.as_ptr(),
                        &ni,
                        &0.0,
                        out.as_mut_ptr(),
                        &ni,
                    )
                };
                black_box(&out);
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
