//! The map of the project's own MCAP (`auv run -o x.mcap`): every number of `/state`,
//! `/input`, `/actuator` and `/setpoint` as the CSV column of the same name (NED/FRD and SI
//! already), rows at the `/state` log times. Used when a log is converted without `--map`.

use crate::source::FileInfo;

/// The map text for files written by `auv run -o x.mcap`, or `None` when a file is not one
/// (it must have the `/state` topic of schema `auv.State`).
pub fn auv_mcap_map(files: &[FileInfo]) -> Option<String> {
    let mut text = String::from(
        "# The map of auv's own MCAP (auv run -o x.mcap): NED/FRD and SI already.\n\
         [time]\nbase = \"/state\"\nstamps = \"log\"\n",
    );
    let mut any = false;
    let mut seen: Vec<String> = Vec::new();
    for f in files {
        let state = f
            .topics
            .iter()
            .any(|t| t.topic == "/state" && t.schema == "auv.State");
        if !state {
            return None;
        }
        for t in &f.topics {
            let hold = match t.topic.as_str() {
                "/state" | "/actuator" => false,
                "/input" | "/setpoint" => true,
                _ => continue,
            };
            for (name, _) in &t.fields {
                if name == "t" || name.ends_with("_deg") || name.contains(['"', '\\', '\n']) {
                    continue;
                }
                if seen.contains(name) {
                    continue;
                }
                seen.push(name.clone());
                any = true;
                text.push_str(&format!(
                    "[columns.\"{name}\"]\ntopic = \"{}\"\nfield = \"{name}\"\nhold = {hold}\n",
                    t.topic
                ));
            }
        }
    }
    any.then_some(text)
}
