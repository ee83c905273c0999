//! In-memory columns of every recorded scalar channel, keyed by the stable entity paths that
//! the recording and the CSV use. Vector channels are split as `path:y` / `path:z`.

/// Scalar channels at the record period, time in integer nanoseconds.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    pub names: Vec<String>,
    pub time_ns: Vec<i64>,
    pub data: Vec<Vec<f64>>,
}

impl Trace {
    pub fn new(names: Vec<String>) -> Self {
        let data = vec![Vec::new(); names.len()];
        Self {
            names,
            time_ns: Vec::new(),
            data,
        }
    }

    /// Empty columns with room for `rows` rows each.
    pub fn with_capacity(names: Vec<String>, rows: usize) -> Self {
        let data = (0..names.len()).map(|_| Vec::with_capacity(rows)).collect();
        Self {
            names,
            time_ns: Vec::with_capacity(rows),
            data,
        }
    }

    pub fn push(&mut self, t_ns: u64, row: &[f64]) {
        self.time_ns.push(t_ns as i64);
        for (col, v) in self.data.iter_mut().zip(row) {
            col.push(*v);
        }
    }

    /// The column named `name`, if recorded.
    pub fn channel(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.data[i].as_slice())
    }

    /// Time of every row in seconds.
    pub fn time_s(&self) -> Vec<f64> {
        self.time_ns.iter().map(|&t| t as f64 * 1e-9).collect()
    }

    pub fn len(&self) -> usize {
        self.time_ns.len()
    }

    pub fn is_empty(&self) -> bool {
        self.time_ns.is_empty()
    }
}

/// One frame of the 3D scene.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneFrame {
    pub t_ns: u64,
    /// (start, end) of each link in (y, z).
    pub links: Vec<([f64; 2], [f64; 2])>,
    pub x0_m: [f64; 2],
    pub tip_m: [f64; 2],
    pub force_true_n: [f64; 2],
    pub force_est_n: [f64; 2],
    /// Pendulum bob centre, when there is one.
    pub bob_m: Option<[f64; 2]>,
    /// The controller's reconstructed surface point (NaN out of contact).
    pub surface_point_m: [f64; 2],
}
