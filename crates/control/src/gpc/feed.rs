//! What a GPC channel's estimator is fed, shared by the SISO and MIMO controllers: the raw
//! y and u, or with `t_filter_estimation` the T-filtered y/C and u/C that the channel's
//! [`ChannelDesign`] computes anyway (Clarke, Mohtadi & Tuffs 1987). Each function keeps
//! the design's and the model's histories in step; none allocates.

use super::design::ChannelDesign;
use crate::model::OnlineModel;

/// Fills both histories for a plant at rest at `y0`, `u0` ([`crate::Controller::start`]).
pub(super) fn start(
    design: &mut ChannelDesign,
    model: &mut OnlineModel,
    filtered: bool,
    y0: f64,
    u0: &[f64],
) {
    design.reset(y0);
    if filtered {
        let yf = design.filtered_level(y0);
        let uf = design.reset_inputs(u0);
        model.start(yf, uf);
    } else {
        model.start(y0, u0);
    }
}

/// Records y(t) at the start of sample t in the design and updates the estimate with it.
pub(super) fn observe(design: &mut ChannelDesign, model: &mut OnlineModel, filtered: bool, y: f64) {
    if filtered {
        design.observe(y);
        model.update(design.filtered_output());
    } else {
        model.update(y);
        design.observe(y);
    }
}

/// Records y(t), u(t) in the model's regressor at the end of sample t (the design has
/// observed y(t)).
pub(super) fn push(
    design: &mut ChannelDesign,
    model: &mut OnlineModel,
    filtered: bool,
    y: f64,
    u: &[f64],
) {
    if filtered {
        let yf = design.filtered_output();
        let uf = design.filter_inputs(u);
        model.push(yf, uf);
    } else {
        model.push(y, u);
    }
}
