//! `trike-topology` used alone: the mobility of a double-wishbone corner
//! with an S–S tie rod (Grübler–Kutzbach and its passive self-spin DoF),
//! and the atlas of (9, 11) chains the paper's §2.2 synthesises from.
//!
//! `cargo run -p trike-topology --example wishbone_mobility`

#![allow(clippy::print_stdout)] // an example prints its results

use trike_topology::atlas::{AtlasRequest, enumerate};
use trike_topology::mobility::spatial_mobility;
use trike_topology::{ChainGraph, JointKind};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // Ground (body), upper and lower arms on revolutes, an upright on two
    // balls, a steering rack on a slide and a tie rod on two balls.
    let mut g = ChainGraph::new("body");
    let body = g.ground();
    let upper = g.add_link("upper_arm");
    let lower = g.add_link("lower_arm");
    let upright = g.add_link("upright");
    let rack = g.add_link("rack");
    let tie = g.add_link("tie_rod");
    let joints: [(&str, _, _, JointKind); 7] = [
        ("upper_pivot", body, upper, JointKind::Revolute),
        ("lower_pivot", body, lower, JointKind::Revolute),
        ("upper_ball", upper, upright, JointKind::Spherical),
        ("lower_ball", lower, upright, JointKind::Spherical),
        ("rack_slide", body, rack, JointKind::Prismatic),
        ("tie_inner", rack, tie, JointKind::Spherical),
        ("tie_outer", tie, upright, JointKind::Spherical),
    ];
    for (name, a, b, k) in joints {
        g.add_joint(name, a, b, k)?;
    }
    let m = spatial_mobility(&g);
    println!(
        "corner {}: Grübler {} DoF, {} passive, {} effective (travel and steer)",
        g.joint_signature(),
        m.grubler,
        m.passive_count(),
        m.effective()
    );
    for p in &m.passive {
        println!("  passive: {}", p.describe(&g));
    }
    let generalized = enumerate(&AtlasRequest::generalized(9, 11))?;
    let kinematic = enumerate(&AtlasRequest::kinematic(9, 11))?;
    println!(
        "atlas (9 links, 11 joints): {} generalized chains, {} kinematic",
        generalized.len(),
        kinematic.len()
    );
    Ok(())
}
