// Position step of the chapter-6 test station under adaptive GPC, short enough to run in
// real time on the rig through its DAQ (section 6.1.3.1, Fig. 6-6).
//
// Simulated:  hydrac run scripts/daq/rig-gpc-step.rhai
// On the DAQ: hydrac run scripts/daq/rig-gpc-step.rhai --daq /dev/ttyUSB0 --map scripts/daq/rig-map.toml
// Without hardware, start the emulator first (docs/daq.md):
//             hydrac rig serve --map scripts/daq/rig-map.toml --link /tmp/rig-daq &
//             hydrac run scripts/daq/rig-gpc-step.rhai --daq /tmp/rig-daq --map scripts/daq/rig-map.toml
//
// Tuning (6-13): N1 = 1, N2 = 22, Nu = 1, lambda_c = 0.005, lambda_r = 1.0,
// lambda_f = 0.99, T = 10 ms, with hydrac's best-fig6-6 devices (beyond the thesis): an
// inverse dead-band between law and valve (`dead_band_comp`), so no estimation gate, and
// the model started from `hydrac linearize --plant rig --input u --output x --dt 0.01`
// with P0 = (100/7) I. Positions are in metres, the command in volts.
//
// Measured (simulated rig, `hydrac run scripts/daq/rig-gpc-step.rhai`): overshoot 0.61 %,
// 2 % settling 0.38 s after the step, 0.06 mm from the set-point at 2 s. (With the thesis'
// own start (6-12) and gate instead, the same step overshot 84 % while the model adapted.)
//
// Choices where the text is silent: the step (0.15 m -> 0.17 m at 0.2 s) and the 2 s
// duration are ours, small and short so that a run on the real rig stays inside the
// stroke and a test over the emulator takes little wall time; the thesis' D/U sum bounds
// are not used (the control crate's defaults hold); the 0.4 V dead-band is the `rig`
// preset's, so a real valve's own dead-band belongs in `dead_band_comp`.

let rig = plant("rig");
sample_time(0.01);
duration(param("duration_s", 2.0));
seed(1);

let x0 = param("x0_m", 0.15);
let step = param("step_m", 0.02);

let tuning = #{n1: 1, n2: param("n2", 22), nu: 1, lambda_c: param("lambda_c", 0.005),
               lambda_r: 1.0, u_limits: [-1.4, 1.4],
               model: #{lambda_f: 0.99, p0_diag: 100.0 / 7.0,
                        theta0: [-2.27630, 1.72563, -0.44933, 1.16105e-4, 3.79806e-4, 7.7777e-5, 0.0]}};

// The inverse dead-band (0.4 V) between law and valve: the law commands +-1.4 V, the valve
// gets up to +-1.8 V.
loop_siso("x", gpc(tuning), steps([[0.0, x0], [0.2, x0 + step]]),
          #{input: "u", dead_band_comp: 0.4});

window("after the step", 0.2, 2.0);
