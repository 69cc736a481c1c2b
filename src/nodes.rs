//! `a2v nodes`: the nodes this binary runs, with their parameters and the built-in actions.

use anyhow::Result;

pub fn run() -> Result<()> {
    let kinds = crate::run::kinds();
    for k in &kinds {
        println!("{} — {}", k.exec, k.description);
        for p in (k.params)() {
            let constraints = match p.constraints() {
                c if c.is_empty() => c,
                c => format!(" ({c})"),
            };
            println!(
                "    {:<18} {:<14} default {:<10} {}{constraints}",
                p.name,
                a2v_graph::params::type_name(&p.default),
                show(&p.default),
                p.description()
            );
        }
        if k.exec == "motion_generator" {
            let catalogue = a2v_motion_generator::shipped::Catalogue::shipped()?;
            let models: Vec<&str> = catalogue
                .models
                .iter()
                .map(|(name, _)| name.as_str())
                .collect();
            println!(
                "    actions of the built-in models ({}): {}",
                models.join(", then "),
                catalogue.action_names().join(", ")
            );
        }
    }
    Ok(())
}

fn show(v: &a2v_graph::ParameterValue) -> String {
    match v {
        a2v_graph::ParameterValue::String(s) => format!("{s:?}"),
        a2v_graph::ParameterValue::StringArray(a) => format!("{a:?}"),
        a2v_graph::ParameterValue::Double(d) => format!("{d:?}"),
        a2v_graph::ParameterValue::Integer(i) => i.to_string(),
        a2v_graph::ParameterValue::Boolean(b) => b.to_string(),
        other => format!("{other:?}"),
    }
}
