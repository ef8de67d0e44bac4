//! `pathreel plan`: the A* path, or a MovingAI benchmark's problems checked.

use std::process::ExitCode;

use anyhow::Result;

use super::*;

pub(super) fn check_scen(
    scen: &std::path::Path,
    cut_corners: bool,
    json: bool,
) -> Result<ExitCode> {
    let check = pathreel::plan::map_file::check_scen(scen, cut_corners)?;
    if json {
        outln!("{}", serde_json::to_string_pretty(&check)?);
    } else {
        outln!(
            "{}: {} problems on {}, cut_corners = {cut_corners}",
            scen.display(),
            check.problems,
            check.maps.join(", ")
        );
        outln!(
            "cost equals the published optimal length (within 1e-4): {} of {}; largest \
             difference {:.2e}",
            check.matched,
            check.problems,
            check.worst_difference
        );
        for (map, start, goal, cost, optimal) in check.mismatches.iter().take(10) {
            let cost = cost.map_or("no path".to_string(), |c| format!("{c:.8}"));
            outln!("  differs: {map} {start:?} → {goal:?}: {cost}, published {optimal:.8}");
        }
    }
    Ok(if check.matched == check.problems {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

pub(super) fn exec(scenario: &Scenario, json: bool) -> Result<()> {
    let plan = Plan::from_scenario(scenario)?;
    if json {
        let value = serde_json::json!({
            "cells": plan.path.cells.len(),
            "cost": plan.path.cost,
            "expanded": plan.path.expanded,
            "path": plan.path.cells.iter().map(|&(r, c)| [r, c]).collect::<Vec<_>>(),
            "waypoints": plan.waypoints,
            "cell_size_m": plan.cell_size_m,
            "rows": plan.grid.rows(),
            "walls": plan.grid.cells_of(pathreel::plan::Cell::Wall).map(|(r, c)| [r, c]).collect::<Vec<_>>(),
        });
        outln!("{}", serde_json::to_string_pretty(&value)?);
        return Ok(());
    }
    let (start, goal) = (plan.grid.start, plan.grid.goal);
    let navfn = scenario.planner.algorithm() == pathreel::scenario::PlannerAlgorithm::Navfn;
    outln!(
        "{} from (row {}, col {}) to (row {}, col {}){}",
        if navfn { "NavFn" } else { "A*" },
        start.0,
        start.1,
        goal.0,
        goal.1,
        if navfn {
            String::new()
        } else {
            format!(", cut_corners = {}", scenario.planner.cut_corners)
        }
    );
    outln!("cells:    {}", plan.path.cells.len());
    outln!("cost:     {:.2}", plan.path.cost);
    outln!(
        "{} {}",
        if navfn { "updated: " } else { "expanded:" },
        plan.path.expanded
    );
    outln!("waypoints ({}):", plan.waypoints.len());
    for [x, y] in &plan.waypoints {
        outln!("  ({x:.2}, {y:.2})");
    }
    outln!("planners on this map (best of 3, one core):");
    for row in pathreel::plan::bench::compare_planners(scenario, 3)? {
        outln!(
            "  {:<6} {:>8.1} ms  length {:>7.2} m  clearance {:.2} m",
            row.planner,
            row.ms,
            row.length_m,
            row.clearance_m
        );
    }
    Ok(())
}
