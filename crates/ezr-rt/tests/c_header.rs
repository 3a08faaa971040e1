//! `include/ezr_driver.h` matches the Rust messages: a C program built from the header
//! prints every struct's size and each field's offset, compared with `size_of` and
//! `offset_of!` here. Needs a C compiler (`cc`), as CI machines have.

use ezr_rt::msg::{GaitCommandMsg, JointCommand, PlanTelemetry, SensorFrame, Status};
use std::mem::{offset_of, size_of};
use std::process::Command;

macro_rules! fields {
    ($t:ty, $c:literal, [$($f:ident),*]) => {
        vec![
            (format!("{} size", $c), size_of::<$t>()),
            $((format!("{} {}", $c, stringify!($f)), offset_of!($t, $f)),)*
        ]
    };
}

#[test]
fn the_c_header_has_the_rust_layout() {
    let expected = [
        fields!(
            SensorFrame,
            "ezr_sensor_frame",
            [
                version,
                joint_count,
                sequence,
                stamp_ns,
                driver_pid,
                base_valid,
                q,
                qd,
                foot_wrench,
                imu_orientation,
                imu_angular_velocity,
                imu_linear_acceleration,
                base_position,
                base_velocity
            ]
        ),
        fields!(
            JointCommand,
            "ezr_joint_command",
            [
                version,
                joint_count,
                sequence,
                stamp_ns,
                sensor_sequence,
                mode,
                reserved,
                q_ref,
                qd_ref,
                tau_ff,
                kp,
                kd,
                max_torque
            ]
        ),
        fields!(
            Status,
            "ezr_status",
            [
                version,
                state,
                reason,
                reserved,
                tick,
                stamp_ns,
                frames_received,
                frames_rejected,
                ticks_without_frame,
                deadline_misses,
                plan_time,
                ik_budget_exhausted
            ]
        ),
        fields!(
            PlanTelemetry,
            "ezr_plan_telemetry",
            [
                version,
                phase,
                support_foot,
                zmp_valid,
                command_sequence,
                t,
                com_ref,
                zmp_ref,
                stance_sole,
                grf_ref,
                zmp_cmd,
                com_cmd,
                com_driven,
                feet_ref,
                heading
            ]
        ),
        fields!(
            GaitCommandMsg,
            "ezr_gait_command",
            [
                version,
                gait,
                sequence,
                stamp_ns,
                sender_pid,
                count,
                speed,
                yaw_rate,
                flight_time,
                lateral_speed
            ]
        ),
    ]
    .concat();
    let mut c = String::from(
        "#include <stdio.h>\n#include <stddef.h>\n#include \"ezr_driver.h\"\nint main(void) {\n",
    );
    for (name, _) in &expected {
        let mut it = name.split(' ');
        let (ty, field) = (it.next().unwrap(), it.next().unwrap());
        if field == "size" {
            c += &format!("printf(\"{name} %zu\\n\", sizeof({ty}));\n");
        } else {
            c += &format!("printf(\"{name} %zu\\n\", offsetof({ty}, {field}));\n");
        }
    }
    c += "return 0; }\n";
    let dir = std::env::temp_dir().join(format!("ezr_c_header_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let src = dir.join("layout.c");
    let exe = dir.join("layout");
    std::fs::write(&src, c).unwrap();
    let include = concat!(env!("CARGO_MANIFEST_DIR"), "/include");
    let built = Command::new("cc")
        .args(["-std=c11", "-Wall", "-Werror", "-I", include, "-o"])
        .arg(&exe)
        .arg(&src)
        .output()
        .expect("a C compiler `cc`");
    assert!(
        built.status.success(),
        "{}",
        String::from_utf8_lossy(&built.stderr)
    );
    let out = Command::new(&exe).output().unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    let got: Vec<(String, usize)> = text
        .lines()
        .map(|l| {
            let (k, v) = l.rsplit_once(' ').unwrap();
            (k.to_string(), v.parse().unwrap())
        })
        .collect();
    assert_eq!(got, expected);
}
