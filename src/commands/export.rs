//! `ddarm export`: writes a world's plant arm as URDF ([`ddarm::output::urdf`]) and, with
//! `--states N`, the model's dynamics at N random states beside it
//! ([`ddarm::output::dynamics_table`]), for cross-checks with other tools.

use super::Common;
use ddarm::experiment::Experiment;
use ddarm::output::dynamics_table::dynamics_table;
use ddarm::output::urdf::to_urdf;
use ddarm::output::{check_writable, write_whole, RecordError};
use std::path::Path;

/// `text` into `path`, whole ([`write_whole`]), the error naming the file.
fn write_text(path: &Path, text: &str) -> Result<(), RecordError> {
    write_whole(path, text.as_bytes()).map_err(|source| RecordError::Io {
        path: path.display().to_string(),
        source,
    })
}

/// `ddarm export --world NAME --urdf FILE [--states N --states-out FILE]`.
pub fn run(common: &Common, urdf: &Path, states: Option<(usize, &Path)>) -> anyhow::Result<()> {
    let name = common.world.clone().unwrap_or_else(|| "collision".into());
    let case = Experiment::first(&name, &common.sets, &common.knobs)?;
    let plant = &case.cfg.plant;
    let chain = plant.chain();
    // The paper's arms' ranges are symmetric, ± the upper bound.
    let ranges = plant.chain_ranges_rad().map(|[_, hi]| hi);
    let range = &ranges[..chain.dof()];
    check_writable(urdf)?;
    if let Some((_, out)) = states {
        check_writable(out)?;
    }
    let robot = format!("ddarm-{}", case.world.name);
    let comment = format!(
        "written by ddarm export, world {name}: the plant's arm of {} ({} joints, relative coordinates q = ({}θ2, θ3 − θ2), {}axes 2 and 3 along x, links along −z); link inertias about the centre of mass J0i − Mi li² about {}, as the simulator's plant; gravity {} m/s² along −z; the plant's stiction, armature and output chain are not in URDF",
        case.world.path.display(),
        chain.dof(),
        if plant.link1.is_some() { "q1, " } else { "" },
        if plant.link1.is_some() { "axis 1 vertical, " } else { "" },
        if plant.link1.is_some() {
            format!(
                "the axes across a link, ½ Mi r² about it (rods of radius {} m, docs/paper.md §11)",
                plant.rod_radius_m
            )
        } else {
            "every axis".to_string()
        },
        plant.gravity_m_s2
    );
    // A URDF arm's plant is its file under [plant.joints] and [plant.deviation]: the chain as
    // the simulator runs it, which its file alone is not.
    let comment = match &plant.urdf {
        Some(u) => format!(
            "written by ddarm export, world {name}: the plant's own chain of {} ({} joints) as the simulator runs it — the file's links under [plant.deviation] and [plant.joints] ({}); gravity {} m/s² along −z; the plant's armature and output chain are not in URDF",
            u.file,
            chain.dof(),
            case.cfg
                .provenance
                .plant_deviation
                .as_deref()
                .unwrap_or("no deviation"),
            plant.gravity_m_s2
        ),
        None => comment,
    };
    write_text(urdf, &to_urdf(&chain, &robot, range, &comment))?;
    println!(
        "urdf       {} ({} joints, {:.4} kg)",
        urdf.display(),
        chain.dof(),
        chain.mass_kg()
    );
    if let Some((n, out)) = states {
        write_text(out, &dynamics_table(&chain, range, n, 27))?;
        println!(
            "states     {} ({n} states: M, RNEA, gravity, tip Jacobian, regressor)",
            out.display()
        );
    }
    Ok(())
}
