//! The hot paths allocate nothing after construction: counted with a global allocator
//! wrapper around the system allocator.

use hydrac_estim::{
    ArxRegressor, ArxSpec, Estimator, Rls, RlsConfig, UdRls, UdRlsConfig, WindupGuard,
};

#[path = "../../../tests/support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocs_here;

#[global_allocator]
static GLOBAL: counting_alloc::Counting = counting_alloc::Counting;

#[test]
fn updates_and_pushes_do_not_allocate() {
    let spec = ArxSpec {
        na: 6,
        nb: 5,
        delay: 1,
        n_inputs: 2,
        offset: true,
    };
    let n = spec.n_params();
    let mut reg = ArxRegressor::new(spec).unwrap();
    let mut ud = UdRls::new(UdRlsConfig {
        windup: WindupGuard::ConstantTrace { max_trace: 50.0 },
        d_cap: Some(vec![5.0; n]),
        ..UdRlsConfig::new(0.98, 10.0, vec![0.0; n]).with_thesis_gpc_bounds()
    })
    .unwrap();
    let mut rls = Rls::new(RlsConfig {
        lambda: 0.98,
        p0_diag: 10.0,
        theta0: vec![0.0; n],
    })
    .unwrap();
    let before = allocs_here();
    let mut acc = 0.0;
    for t in 0..5000 {
        let x = t as f64 * 0.01;
        let y = x.sin();
        acc += ud.update(reg.phi(), y);
        acc += rls.update(reg.phi(), y);
        reg.push(y, &[x.cos(), (2.0 * x).sin()]);
    }
    let after = allocs_here();
    assert!(acc.is_finite());
    assert_eq!(
        after - before,
        0,
        "{} allocations in the hot path",
        after - before
    );
}
