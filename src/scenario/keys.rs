//! The key reference (docs/scenarios.md): every key's default, range and meaning, from the
//! sections' doc comments, the embedded default and the validator's ranges.

use super::*;

/// One scenario key as docs/scenarios.md lists it.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyDoc {
    /// `section.key`.
    pub key: String,
    /// The embedded default's value as TOML, or `absent`.
    pub default: String,
    /// The numeric range the validator checks, as `[low, high]` or `(low, high]`; empty for a
    /// key without one.
    pub range: String,
    /// The field's doc comment, without its `Default …` sentence.
    pub meaning: String,
    /// The value the doc comment's `Default …` sentence names, if it has one.
    pub doc_default: Option<String>,
}

/// Every key of every section, from the section types' doc comments, the embedded default and
/// [`Scenario::numeric_ranges`]: the one source of the key reference.
pub fn key_reference() -> Result<Vec<KeyDoc>> {
    let article = Scenario::article()?;
    let values = toml::Value::try_from(&article)
        .map_err(|e| ScenarioError::new("embedded default scenario", e.to_string()))?;
    let ranges = article.numeric_ranges();
    let sections = [
        MapParams::KEYS,
        PlannerParams::KEYS,
        NavfnParams::KEYS,
        GlobalCostmapParams::KEYS,
        ControlParams::KEYS,
        CostmapParams::KEYS,
        RppParams::KEYS,
        MppiParams::KEYS,
        PhysicsParams::KEYS,
        SensingParams::KEYS,
        LidarParams::KEYS,
        AmclParams::KEYS,
        RobotParams::KEYS,
        RenderParams::KEYS,
        ReplayParams::KEYS,
        Nav2Params::KEYS,
    ];
    // The critics' tables share their key types: each critic's keys under its own name.
    let critic = |name: &'static str, keys: &'static [(&'static str, &'static str)]| {
        keys.iter().map(move |&(key, doc)| {
            let field = key.rsplit('.').next().unwrap_or(key);
            (format!("control.mppi.{name}.{field}"), doc)
        })
    };
    let critics = MPPI_CRITICS.iter().flat_map(|&name| {
        let keys = match name {
            "CostCritic" => CostCriticParams::KEYS,
            "PathAlignCritic" | "PathFollowCritic" | "PathAngleCritic" => PathCriticParams::KEYS,
            _ => CriticParams::KEYS,
        };
        critic(name, keys)
    });
    let all = sections
        .iter()
        .flat_map(|s| s.iter().map(|&(key, doc)| (key.to_string(), doc)))
        .chain(critics);
    let mut keys = Vec::new();
    for (key, doc) in all {
        let key = key.as_str();
        let default = key
            .split('.')
            .try_fold(&values, |table, part| table.get(part))
            .map_or_else(|| "absent".to_string(), |v| shown_default(key, v));
        let range = ranges
            .iter()
            .find(|r| r.0 == key || r.0.strip_prefix(key).is_some_and(|i| i.starts_with('[')))
            .map(|&(name, _, low, high, low_allowed)| {
                let open = if low_allowed { '[' } else { '(' };
                let each = if name == key { "" } else { "each " };
                format!("{each}{open}{low}, {high}]")
            })
            .unwrap_or_default();
        let (meaning, doc_default) = split_default(doc);
        keys.push(KeyDoc {
            key: key.to_string(),
            default,
            range,
            meaning,
            doc_default,
        });
    }
    Ok(keys)
}

/// A default as the table shows it: TOML, with a long list of strings (the article's map rows)
/// summarised.
fn shown_default(key: &str, value: &toml::Value) -> String {
    match value {
        toml::Value::Array(items) if key == "map.rows" => {
            format!("the article's {} rows", items.len())
        }
        other => other.to_string(),
    }
}

/// A doc comment as one line, and the value of its `Default X.` sentence taken out.
fn split_default(doc: &str) -> (String, Option<String>) {
    let text = doc.split_whitespace().collect::<Vec<_>>().join(" ");
    let Some(at) = text.find("Default ") else {
        return (text, None);
    };
    let rest = &text[at + "Default ".len()..];
    let end = rest.find(". ").map_or(rest.len(), |e| e + 1);
    let value = rest[..end].trim_end_matches('.').to_string();
    let meaning = format!("{}{}", &text[..at], rest[end..].trim_start());
    (meaning.trim().to_string(), Some(value))
}

/// The key reference as a Markdown table: key, default, range, meaning.
pub fn key_table_markdown() -> Result<String> {
    let mut out = String::from("| key | default | range | meaning |\n| --- | --- | --- | --- |\n");
    let cell = |s: &str| s.replace('|', "\\|");
    for k in key_reference()? {
        let range = if k.range.is_empty() {
            "–".to_string()
        } else {
            k.range.clone()
        };
        out.push_str(&format!(
            "| `{}` | `{}` | {} | {} |\n",
            k.key,
            cell(&k.default),
            range,
            cell(&k.meaning)
        ));
    }
    Ok(out)
}
