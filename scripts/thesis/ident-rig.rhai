// Not a thesis figure: the off-line identification experiment of section 6.1.3 (Figs. 6-3,
// 6-4, 6-17, 6-26) on the simulated test station, which gives the chapter-6 scripts their
// starting models. The thesis ran it with the feedback path removed and a signal generator
// in its place; its Fig. 6-4 input is not described in the text. hydrac's scenarios have
// no open-loop input, so the generator here is a weak proportional loop whose set-point is a
// pseudo-random binary sequence (+-amp around the start, switching every hold_ms): the
// command is dominated by kp * amp, beyond the valve's 0.4 V dead-band most of the time,
// and the loop only keeps the integrating piston from drifting to a stroke end.
//
//   hydrac run scripts/thesis/ident-rig.rhai --out /tmp/id-x
//   hydrac identify /tmp/id-x/run.mcap --u '/actuator.u[0]' --y '/plant.x' --na 3 --nb 2
//   hydrac identify /tmp/id-x/run.mcap --u '/actuator.u[0]' --y '/plant.x' --na 2 --nb 1 \
//       --y-derivative
//   hydrac run scripts/thesis/ident-rig.rhai --set signal=f --out /tmp/id-f
//   hydrac identify /tmp/id-f/run.mcap --u '/actuator.u[0]' --y '/plant.f' --na 3 --nb 2
//
// (position model (6-8)/(6-9), velocity model (6-10)/(6-11) from the differenced
// position, force model (6-21)/(6-22) on the 3404 N/m springs; metres, m/s, newtons and
// volts, the units the chapter-6 loops see). The fitted numbers and how close they are to
// (6-12), (6-14) and (6-24) are in the headers of fig6-6.rhai, fig6-18.rhai and
// fig6-27.rhai.
//
// Choices (ours): position: set-point 0.15 +- 0.03 m, kp = 30 V/m, switching every
// 100 ms (measured: |u| beyond the 0.4 V dead-band on 93 % of the samples, at most
// 1.44 V, x within [0.132, 0.168] m); force: springs of 3404 N/m pre-loaded to 40 N (as
// the thesis' force runs start), set-point 40 +- 20 N, kp = 0.05 V/N, switching every
// 100 ms (|u| beyond the dead-band on 64 % of the samples, at the 1.8 V limit on 23 %;
// the logged command is the applied one; f within [6.7, 77.4] N, always in contact).
// 20 s of data at T = 10 ms.

let signal = param("signal", "x");
let stiff = param("k_env", 3404.0);
let rig = if signal == "f" { plant("rig_spring") } else { plant("rig") };
if signal == "f" {
    rig.set("k_env", stiff);
    rig.initial(#{x: 0.15 + 40.0 / stiff});
}
sample_time(0.01);
duration(param("duration_s", 20.0));
seed(1);

let centre = if signal == "f" { 40.0 } else { 0.15 };
let amp = param("amp", if signal == "f" { 20.0 } else { 0.03 });
let kp = param("kp", if signal == "f" { 0.05 } else { 30.0 });
let hold_ms = param("hold_ms", 100);
// A linear congruential generator: the same sequence on every run.
let pts = [[0.0, centre]];
let s = 12345;
let k = 1;
let n = 20000 / hold_ms;
while k < n {
    s = (s * 1103515245 + 12345) % 2147483648;
    let v = if (s / 65536) % 2 == 0 { centre + amp } else { centre - amp };
    pts.push([k * hold_ms * 0.001, v]);
    k += 1;
}
let law = pid(#{kp: kp, ki: 0.0, kd: 0.0, u_limits: [-1.8, 1.8]});
loop_siso(signal, law, steps(pts), #{input: "u"});
record(["x", "v", "f", "p_i", "p_o"]);
