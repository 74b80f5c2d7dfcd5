//! The CPU path's recorder: SI rows of the history channels while a scenario runs.

use crate::model::history::{history_channels, HISTORY_CHANNELS};
use crate::model::state::{Aux, State};
use crate::model::{Real, Recorder};

/// Collects SI rows while a scenario runs.
#[derive(Default)]
pub struct SiRecorder {
    pub rows: Vec<[f64; HISTORY_CHANNELS]>,
}

impl<T: Real> Recorder<T> for SiRecorder {
    fn record(&mut self, t_s: T, y: &State<T>, a: &Aux<T>) {
        self.rows
            .push(history_channels(t_s, y, a).map(|v| v.to_f64()));
    }
}
