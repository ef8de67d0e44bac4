//! `pathreel experiments`: the article's table and verdicts, or a scenario's own runs.

use anyhow::Result;

use super::*;

pub(super) fn exec(scenario: &Scenario, json: bool) -> Result<()> {
    let report = pathreel::experiments::report(scenario)?;
    if json {
        outln!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        out!("{}", report.to_text());
    }
    Ok(())
}
