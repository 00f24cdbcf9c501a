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
// lambda_f = 0.99, T = 10 ms; the model starts at the off-line estimate (6-12), and
// estimation is switched off while the command lies in the valve's dead-band (+-0.4 V),
// as the thesis did on the rig. Positions are in metres, the command in volts.
//
// Measured (simulated rig, `hydrac run scripts/daq/rig-gpc-step.rhai`): the step overshoots
// to 0.1869 m while the model adapts (84 %; Fig. 6-6 too overshoots at first, while the
// parameters are being identified), then the integrating action through the dead-band brings it
// back to 0.35 mm of the set-point by 2 s. Over the emulated DAQ (idle machine) the run is
// within 0.84 mm of the simulated one at every sample and ends 0.43 mm from the set-point.
//
// Choices where the text is silent: the step (0.15 m -> 0.17 m at 0.2 s) and the 2 s
// duration are ours, small and short so that a run on the real rig stays inside the
// stroke and a test over the emulator takes little wall time; the thesis' D/U sum bounds
// are not used (the control crate's defaults hold).

let rig = plant("rig");
sample_time(0.01);
duration(param("duration_s", 2.0));
seed(1);

let x0 = param("x0_m", 0.15);
let step = param("step_m", 0.02);

let tuning = #{n1: 1, n2: param("n2", 22), nu: 1, lambda_c: param("lambda_c", 0.005),
               lambda_r: 1.0, gate_band: 0.4,
               model: #{lambda_f: 0.99,
                        theta0: [-2.3, 1.82, -0.48, 0.00011, 0.00025, 0.00018, 0.0]}};

loop_siso("x", gpc(tuning), steps([[0.0, x0], [0.2, x0 + step]]));

window("after the step", 0.2, 2.0);
