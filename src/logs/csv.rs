//! CSV logs: a header naming `t` (s), `x`, `y` (m) and `yaw` (rad) or `yaw_deg`, then one pose
//! per line. pathreel's own trace columns (`t_s`, `x_m`, `y_m`, `yaw_rad`) are read too, and
//! lines starting with `#` are skipped, so a trace pathreel wrote is a log as it is.

use crate::planar::Pose2;

/// The column names accepted for each value, in order of preference.
const TIME: [&str; 2] = ["t", "t_s"];
const X: [&str; 2] = ["x", "x_m"];
const Y: [&str; 2] = ["y", "y_m"];
const YAW: [&str; 2] = ["yaw", "yaw_rad"];
const YAW_DEG: &str = "yaw_deg";

/// The poses of a CSV log, each with its time (s), in file order; errors name the line.
pub fn parse(text: &str) -> Result<Vec<(f64, Pose2)>, String> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
    let Some((header_line, header)) = lines.next() else {
        return Err("empty: no header line".into());
    };
    let names: Vec<String> = header
        .split(',')
        .map(|n| n.trim().trim_matches('"').to_ascii_lowercase())
        .collect();
    let find = |wanted: &[&str]| {
        wanted
            .iter()
            .find_map(|w| names.iter().position(|n| n == w))
    };
    let missing = |what: &str| {
        format!(
            "line {}: the header names no {what} column (it has: {}); a CSV log needs t, x, y and \
             yaw (radians) or yaw_deg",
            header_line + 1,
            names.join(", ")
        )
    };
    let t = find(&TIME).ok_or_else(|| missing("time (t)"))?;
    let x = find(&X).ok_or_else(|| missing("x"))?;
    let y = find(&Y).ok_or_else(|| missing("y"))?;
    let (yaw, in_degrees) = match (find(&YAW), find(&[YAW_DEG])) {
        (Some(i), _) => (i, false),
        (None, Some(i)) => (i, true),
        (None, None) => return Err(missing("yaw or yaw_deg")),
    };
    let mut poses = Vec::new();
    for (n, line) in lines {
        let fields: Vec<&str> = line.split(',').collect();
        let value = |i: usize| -> Result<f64, String> {
            let field = fields
                .get(i)
                .map(|f| f.trim().trim_matches('"'))
                .ok_or_else(|| {
                    format!(
                        "line {}: {} fields, the header has {}",
                        n + 1,
                        fields.len(),
                        names.len()
                    )
                })?;
            match field.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(format!(
                    "line {}: column {} is {field:?}, not a finite number",
                    n + 1,
                    names[i]
                )),
            }
        };
        let yaw = value(yaw)?;
        poses.push((
            value(t)?,
            Pose2::new(
                value(x)?,
                value(y)?,
                if in_degrees { yaw.to_radians() } else { yaw },
            ),
        ));
        let i = poses.len() - 1;
        if i > 0 && poses[i].0 <= poses[i - 1].0 {
            return Err(format!(
                "line {}: t = {} is not after the line before's {}: a CSV log's poses must be in \
                 time order",
                n + 1,
                poses[i].0,
                poses[i - 1].0
            ));
        }
    }
    if poses.is_empty() {
        return Err("no poses after the header".into());
    }
    Ok(poses)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_columns_by_name_in_any_order() {
        let poses = parse("x,extra,t,yaw_deg,y\n1,a,0,90,2\n1.5,b,0.5,180,2\n").unwrap();
        assert_eq!(poses.len(), 2);
        assert_eq!(poses[0].0, 0.0);
        assert_eq!((poses[0].1.x, poses[0].1.y), (1.0, 2.0));
        assert!((poses[0].1.yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        let own = parse("# pathreel trace 1\nt_s,x_m,y_m,yaw_rad,v_left\n0,1,2,0.5,0\n").unwrap();
        assert_eq!(own[0].1.yaw, 0.5);
    }

    #[test]
    fn errors_name_the_line() {
        let e = parse("t,x,y\n0,1,2\n").unwrap_err();
        assert!(e.contains("no yaw or yaw_deg column"), "{e}");
        let e = parse("t,x,y,yaw\n0,1,2,0\n1,1,nan,0\n").unwrap_err();
        assert!(e.starts_with("line 3: column y"), "{e}");
        let e = parse("t,x,y,yaw\n1,1,2,0\n0.5,1,2,0\n").unwrap_err();
        assert!(e.starts_with("line 3: t = 0.5 is not after"), "{e}");
        let e = parse("t,x,y,yaw\n1,1\n").unwrap_err();
        assert!(e.contains("2 fields, the header has 4"), "{e}");
        assert!(parse("").is_err() && parse("t,x,y,yaw\n").is_err());
    }
}
