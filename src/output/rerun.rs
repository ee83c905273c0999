//! rerun's logging SDK under the `rerun::` paths the project writes (issue 37): the items the
//! `rerun` umbrella crate's `sdk` feature re-exports, taken from the two crates it re-exports them
//! from, `re_sdk` and `re_sdk_types` (the same 0.36.3 pin). Depending on those two directly leaves
//! out what the umbrella crate itself pulls in beside them and no run uses — the viewer-side chunk
//! store, entity database and queries, the data-platform client and its authentication (`ring`),
//! OpenTelemetry, `ureq`, `sysinfo`: 45 crates of a cold build. What a run uses is unchanged:
//! the recording stream and its file and gRPC sinks, the archetypes, the blueprint.

pub use re_sdk::log::TimeColumn;
pub use re_sdk::*;
pub use re_sdk_types::archetypes::*;
pub use re_sdk_types::components::{Color, MediaType, Text};
pub use re_sdk_types::{archetypes, components, datatypes, AnyValues};

/// The crates behind the SDK, as the umbrella's `rerun::external` names them.
pub mod external {
    pub use re_sdk::external::*;
    pub use re_sdk_types;
}
