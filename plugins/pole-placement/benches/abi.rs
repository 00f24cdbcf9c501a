//! The cost of the plugin ABI: one step of the example pole-placement law (the (4-7)
//! model, na = 3, nb = 2) run natively, through the function table linked in-process,
//! and through the table of the loaded cdylib (`libhydrac_plugin_pole_placement`, built
//! by cargo next to this benchmark, in `<target>/<profile>/deps/`).

use hydrac_control::plugin::{PluginContext, PluginLibrary};
use hydrac_control::Controller;
use hydrac_plugin_pole_placement::{PolePlacement, PolePlacementConfig};

fn main() {
    divan::main();
}

const CONFIG: &str = r#"{"a": [-2.965052, 2.938502, -0.973449],
    "b": [0.0029540, 0.0117321, 0.0029146], "poles": [0.97, 0.97, 0.97]}"#;

fn context() -> PluginContext {
    PluginContext {
        signals: vec!["theta2".into()],
        ..PluginContext::default()
    }
}

/// Steps `c` on a slowly varying measurement, as a loop would.
fn run(bencher: divan::Bencher, c: &mut dyn Controller) {
    let mut u = [0.0];
    c.start(&[0.0], &[0.0]);
    let mut t = 0u64;
    bencher.bench_local(|| {
        t += 1;
        let y = 1e-3 * ((t % 1000) as f64);
        divan::black_box(c.step(divan::black_box(&[y]), &[0.2], &mut u));
    });
}

/// The law called directly.
#[divan::bench(sample_count = 300, sample_size = 200)]
fn native(bencher: divan::Bencher) {
    let cfg: PolePlacementConfig = serde_json::from_str(CONFIG).unwrap();
    let mut c = PolePlacement::from_plugin(cfg, &context()).unwrap();
    run(bencher, &mut c);
}

/// Through `PluginController` and the macro's shims, linked into this process.
#[divan::bench(sample_count = 300, sample_size = 200)]
fn table_in_process(bencher: divan::Bencher) {
    // SAFETY: the example plugin's own macro-generated exports.
    let lib = unsafe {
        PluginLibrary::from_exports(
            "in-process",
            hydrac_plugin_pole_placement::hydrac_plugin_abi_version,
            hydrac_plugin_pole_placement::hydrac_plugin_vtable,
        )
    }
    .unwrap();
    let mut c = lib.create(CONFIG, &context()).unwrap();
    run(bencher, &mut c);
}

/// Through the loaded cdylib.
#[divan::bench(sample_count = 300, sample_size = 200)]
fn table_loaded_cdylib(bencher: divan::Bencher) {
    let exe = std::env::current_exe().unwrap();
    let file = format!(
        "{}hydrac_plugin_pole_placement{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    );
    let lib = PluginLibrary::load(exe.parent().unwrap().join(file)).unwrap();
    let mut c = lib.create(CONFIG, &context()).unwrap();
    run(bencher, &mut c);
}
