//! The DAQ plant's sample (write the command, wait for the tick, read and check the
//! sensors) allocates nothing after connection, like a simulated plant's `advance`
//! (ARCHITECTURE.md, "No allocation in the control path"). The link is in memory, served
//! by the emulator of `hydrac rig serve`, whose answers allocate nothing either; or a
//! Modbus TCP connection to that emulator served on a thread (the count is per thread).

#[path = "../../../tests/support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocs_here;

#[global_allocator]
static GLOBAL: counting_alloc::Counting = counting_alloc::Counting;

use hydrac_io::daq::serve::{Emulator, EmulatorLink};
use hydrac_io::daq::{DaqPlant, RegisterMap};
use hydrac_plant::Plant;

#[test]
fn a_daq_sample_allocates_nothing() {
    let src = include_str!("../../../scripts/daq/rig-map.toml");
    let map = RegisterMap::parse("rig-map.toml", src).unwrap();
    let emu = Emulator::new(hydrac_plant::preset("rig").unwrap(), map.clone()).unwrap();
    let link = EmulatorLink::new(emu);
    let mut p = DaqPlant::connect(map, link, 0.001).unwrap();
    let mut y = [0.0; 6];
    for _ in 0..5 {
        p.advance(&[0.8], 0.001).unwrap();
    }
    let before = allocs_here();
    for k in 0..50 {
        p.advance(&[if k % 2 == 0 { 0.8 } else { -0.8 }], 0.001)
            .unwrap();
        p.measure(&mut y);
    }
    let n = allocs_here() - before;
    assert_eq!(n, 0, "{n} allocations in 50 DAQ samples");
    assert!(y.iter().all(|v| v.is_finite()), "{y:?}");
}

#[test]
fn a_daq_sample_over_modbus_tcp_allocates_nothing() {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    let src = include_str!("../../../scripts/daq/rig-map.toml");
    let map = RegisterMap::parse("rig-map.toml", src).unwrap();
    let emu = Emulator::new(hydrac_plant::preset("rig").unwrap(), map.clone()).unwrap();
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap().to_string();
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let server = std::thread::spawn(move || {
        hydrac_io::daq::serve::serve_tcp(emu, listener, &s, &mut |_| {}).unwrap()
    });
    let link = hydrac_io::daq::TcpLink::connect(&addr, std::time::Duration::from_secs(5)).unwrap();
    let mut p = DaqPlant::connect(map, link, 0.002).unwrap();
    let mut y = [0.0; 6];
    for _ in 0..5 {
        p.advance(&[0.8], 0.002).unwrap();
    }
    let before = allocs_here();
    for k in 0..50 {
        p.advance(&[if k % 2 == 0 { 0.8 } else { -0.8 }], 0.002)
            .unwrap();
        p.measure(&mut y);
    }
    let n = allocs_here() - before;
    drop(p);
    stop.store(true, Ordering::Relaxed);
    let stats = server.join().unwrap();
    assert_eq!(n, 0, "{n} allocations in 50 DAQ samples over TCP");
    assert!(y.iter().all(|v| v.is_finite()), "{y:?}");
    // Connect (null + read), 55 samples of write + read, the null at the drop.
    assert!(stats.answered >= 2 + 2 * 55, "{stats:?}");
    assert_eq!(stats.exceptions, 0);
}
