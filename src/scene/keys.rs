//! A scene's `[run]` and `[physics]` values changed by TOML path (`physics.opening_angle`,
//! or a bare key found in exactly one of the two tables): what `gi cost` varies, and what
//! `gi sim --restart DIR --set KEY=VALUE` changes in a run under way.

use super::Scene;
use anyhow::{bail, Context};

/// The TOML path of the key `name` of `scene`: a dotted path, or a bare key found in exactly
/// one of the scene's `[run]` and `[physics]` tables. The tables must exist; the key need
/// not: an optional effect that is off by default (e.g. `physics.damping_timescale_s`) is
/// not written in the resolved scene, and reading the changed scene refuses a key that does
/// not exist.
pub fn key_path(scene: &Scene, name: &str) -> anyhow::Result<Vec<String>> {
    let resolved = toml::Table::try_from(scene)?;
    let path: Vec<String> = if name.contains('.') {
        name.split('.').map(str::to_string).collect()
    } else {
        let tables: Vec<&str> = ["run", "physics"]
            .into_iter()
            .filter(|t| {
                resolved
                    .get(*t)
                    .and_then(|v| v.as_table())
                    .is_some_and(|t| t.contains_key(name))
            })
            .collect();
        match tables.as_slice() {
            [t] => vec![t.to_string(), name.to_string()],
            _ => bail!(
                "unknown key '{name}' (a scene key by its TOML path: {}; a key that is off unless set, such as physics.gravity_tolerance, takes its full path)",
                scene_keys(&resolved).join(", ")
            ),
        }
    };
    let (table, key) = path.split_at(path.len() - 1);
    let mut at = &resolved;
    for t in table {
        at = at
            .get(t)
            .and_then(|v| v.as_table())
            .with_context(|| format!("key '{name}': the scene has no table [{t}]"))?;
    }
    if key[0].is_empty() {
        bail!("key '{name}': empty key");
    }
    Ok(path)
}

/// Sets the key at `path` ([`key_path`]) of the resolved scene `resolved` to `value`: a
/// number, boolean or array as written, anything else a string.
pub fn set_value(resolved: &mut toml::Table, path: &[String], value: &str) -> anyhow::Result<()> {
    let (table, key) = path.split_at(path.len() - 1);
    let mut at = resolved;
    for t in table {
        at = at
            .get_mut(t)
            .and_then(|v| v.as_table_mut())
            .with_context(|| format!("the scene has no table [{t}]"))?;
    }
    at.insert(key[0].clone(), toml_value(value));
    Ok(())
}

/// A value as TOML: a number, boolean or array as written, anything else a string.
fn toml_value(v: &str) -> toml::Value {
    toml::from_str::<toml::Table>(&format!("v = {v}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(v.to_string()))
}

/// The keys of the resolved scene's `[run]` and `[physics]` tables, as TOML paths.
fn scene_keys(resolved: &toml::Table) -> Vec<String> {
    ["run", "physics"]
        .into_iter()
        .filter_map(|t| Some((t, resolved.get(t)?.as_table()?)))
        .flat_map(|(t, table)| table.keys().map(move |k| format!("{t}.{k}")))
        .collect()
}
