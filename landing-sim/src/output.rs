//! Writing a run: `log.csv`, `summary.json` and the plots.

use std::io::Write;
use std::path::Path;

use crate::sim::{LogRow, Run};

/// The CSV header of [`write_log`].
pub const HEADER: &str = "t,phase,event,x,y,z,vx,vy,w,phi,theta,psi,x_b,y_b,vx_b,vy_b,psi_b,\
deck_h,deck_w,rel_fwd,rel_left,d,dh,w_rel,est_d,est_dh,est_w_rel,est_ax,est_ay,true_ax,true_ay,\
boat_est_d,cmd_phi,cmd_theta,cmd_psi_rate,cmd_w,cmd_thrust_b,cmd_yaw_rate_b,boat_from_plan,\
b1_stages,h_status,h_iterations,h_us,v_status,v_iterations,v_us,reliable,safety_min_dh,\
touchdown_min_w_rel,violation,back_off_h,back_off_w,h_fallback,v_fallback,relative_lock";

fn row(r: &LogRow, out: &mut String) {
    use std::fmt::Write as _;
    let vals: [f64; 46] = [
        r.t,
        r.phase as f64,
        r.event as f64,
        r.drone[0],
        r.drone[1],
        r.drone[2],
        r.drone_velocity[0],
        r.drone_velocity[1],
        r.drone_velocity[2],
        r.attitude[0],
        r.attitude[1],
        r.attitude[2],
        r.boat[0],
        r.boat[1],
        r.boat_velocity[0],
        r.boat_velocity[1],
        r.boat_heading,
        r.deck[0],
        r.deck[1],
        r.rel_boat_frame[0],
        r.rel_boat_frame[1],
        r.distance,
        r.height_above_deck,
        r.relative_vertical_velocity,
        r.est_distance,
        r.est_height_above_deck,
        r.est_relative_vertical_velocity,
        r.est_wind[0],
        r.est_wind[1],
        r.true_wind[0],
        r.true_wind[1],
        r.boat_est_distance,
        r.drone_cmd[0],
        r.drone_cmd[1],
        r.drone_cmd[2],
        r.drone_cmd[3],
        r.boat_cmd[0],
        r.boat_cmd[1],
        r.boat_from_plan as u8 as f64,
        r.inside_stages as f64,
        r.h_status as f64,
        r.h_iterations as f64,
        r.h_us,
        r.v_status as f64,
        r.v_iterations as f64,
        r.v_us,
    ];
    for (i, v) in vals.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        let _ = write!(out, "{v}");
    }
    let _ = writeln!(
        out,
        ",{},{},{},{},{},{},{},{},{}",
        r.reliable as u8,
        r.safety_min_height,
        r.touchdown_min_velocity,
        r.violation as u8,
        r.back_off[0],
        r.back_off[1],
        r.fallback[0],
        r.fallback[1],
        r.relative_lock
    );
}

/// Writes the log as CSV.
pub fn write_log(run: &Run, path: &Path) -> std::io::Result<()> {
    let mut s = String::with_capacity(run.log.len() * 400);
    s.push_str(HEADER);
    s.push('\n');
    for r in &run.log {
        row(r, &mut s);
    }
    std::fs::write(path, s)
}

/// Writes the summary as pretty JSON.
pub fn write_summary(run: &Run, path: &Path) -> std::io::Result<()> {
    let mut f = std::fs::File::create(path)?;
    serde_json::to_writer_pretty(&mut f, &run.summary)?;
    f.write_all(b"\n")
}

/// Writes `log.csv`, `summary.json` and the PNG plots into `dir` (created if needed); returns
/// the files written.
pub fn write_all(run: &Run, dir: &Path) -> Result<Vec<std::path::PathBuf>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let mut files = vec![dir.join("log.csv"), dir.join("summary.json")];
    write_log(run, &files[0]).map_err(|e| format!("{}: {e}", files[0].display()))?;
    write_summary(run, &files[1]).map_err(|e| format!("{}: {e}", files[1].display()))?;
    files.extend(crate::plot::write_plots(run, dir)?);
    Ok(files)
}
