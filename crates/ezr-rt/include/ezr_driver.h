/* EZR driver interface, version 5: the messages of ezr_rt::msg for drivers in C or C++.
 *
 * Publish-subscribe services over iceoryx2 (use its C or C++ bindings), each payload
 * registered under the type name given here, with this exact size (iceoryx2 refuses a
 * connection whose type name or size differs):
 *
 *   {prefix}/sensors   ezr_sensor_frame   "ezr.SensorFrame.v2"    driver -> loop
 *   {prefix}/commands  ezr_joint_command  "ezr.JointCommand.v2"   loop -> driver
 *   {prefix}/status    ezr_status         "ezr.Status.v2"         loop -> anyone
 *   {prefix}/plan      ezr_plan_telemetry "ezr.PlanTelemetry.v3"  loop -> anyone
 *   {prefix}/gait      ezr_gait_command   "ezr.GaitCommand.v2"    operator -> loop (live)
 *
 * The default prefix is "ezr". Units SI (m, rad, N, N*m, s; stamps in ns). Joint arrays
 * in the robot model's q order; entries past joint_count are zero. Field meanings: see the
 * Rust documentation of ezr_rt::msg (cargo doc -p ezr-rt). A Rust test compiles this
 * header and checks every size and offset against the Rust types.
 *
 * Servo law the driver applies per joint i until the next command:
 *   tau = clamp(kp*(q_ref - q) + kd*(qd_ref - qd) + tau_ff, -max_torque, max_torque)
 * mode: 0 off (no torque), 1 track, 2 hold (the loop's safe state: same law, soft gains).
 */
#ifndef EZR_DRIVER_H
#define EZR_DRIVER_H
#include <stdint.h>

#define EZR_INTERFACE_VERSION 5u
#define EZR_MAX_JOINTS 64

typedef struct {
    uint32_t version;          /* EZR_INTERFACE_VERSION */
    uint32_t joint_count;
    uint64_t sequence;         /* +1 per frame */
    uint64_t stamp_ns;         /* monotonic, driver's time base */
    uint32_t driver_pid;       /* for the loop's liveness check; 0 = unknown */
    uint32_t base_valid;       /* 1: base_position/base_velocity hold an estimate */
    double q[EZR_MAX_JOINTS];  /* rad */
    double qd[EZR_MAX_JOINTS]; /* rad/s */
    double foot_wrench[2][6];  /* [left, right] fx fy fz (N) tx ty tz (N*m), sole frame, about the sole centre */
    double imu_orientation[4]; /* w x y z, base to world */
    double imu_angular_velocity[3];    /* base frame, rad/s */
    double imu_linear_acceleration[3]; /* base frame, m/s^2 */
    double base_position[3];   /* world, m */
    double base_velocity[3];   /* world, m/s */
} ezr_sensor_frame;

typedef struct {
    uint32_t version;
    uint32_t joint_count;
    uint64_t sequence;
    uint64_t stamp_ns;
    uint64_t sensor_sequence;  /* the frame this command answers */
    uint32_t mode;             /* 0 off, 1 track, 2 hold */
    uint32_t reserved;
    double q_ref[EZR_MAX_JOINTS];
    double qd_ref[EZR_MAX_JOINTS];
    double tau_ff[EZR_MAX_JOINTS];
    double kp[EZR_MAX_JOINTS];
    double kd[EZR_MAX_JOINTS];
    double max_torque[EZR_MAX_JOINTS];
} ezr_joint_command;

typedef struct {
    uint32_t version;
    uint32_t state;            /* 0 waiting, 1 running, 2 safe, 3 finished */
    uint32_t reason;           /* 0 none, 1 stale, 2 rejected, 3 driver dead, 4 overruns, 5 control failed */
    uint32_t reserved;
    uint64_t tick;
    uint64_t stamp_ns;
    uint64_t frames_received;
    uint64_t frames_rejected;
    uint64_t ticks_without_frame;
    uint64_t deadline_misses;
    double plan_time;
    uint64_t ik_budget_exhausted; /* ticks whose IK ran out of its per-tick budget (v2) */
} ezr_status;

typedef struct {
    uint32_t version;
    uint32_t phase;            /* 0 none, 1 support, 2 flight, 3 stand */
    int32_t support_foot;      /* 0 left, 1 right, -1 none */
    uint32_t zmp_valid;        /* 1: zmp_ref, zmp_cmd, stance_sole set (support or stand) */
    uint64_t command_sequence;
    double t;
    double com_ref[3];
    double zmp_ref[2];
    double stance_sole[3];     /* the foothold; a stand's origin between the soles */
    double grf_ref;
    double zmp_cmd[2];         /* zmp_ref + the ZMP stabilizer's correction (v2) */
    double com_cmd[3];         /* the CoM target given to the IK (v2) */
    double com_driven[3];      /* the planner's CoM as the ZMP stabilizer drove it (v2) */
    double feet_ref[2][3];     /* planned sole centres [left, right] (v2) */
    double heading;            /* the body's planned heading, yaw about world z, rad (v3) */
} ezr_plan_telemetry;

/* A gait command for a live loop (ezr-rt loop commands --live-commands). The loop reads the
 * newest each tick and takes it when (sender_pid, sequence) is new; a silent or dead
 * publisher keeps the last command. */
typedef struct {
    uint32_t version;          /* EZR_INTERFACE_VERSION */
    uint32_t gait;             /* 0 stand (stop), 1 run, 2 jump, 3 hop */
    uint64_t sequence;         /* +1 per new command of this publisher */
    uint64_t stamp_ns;
    uint32_t sender_pid;
    uint32_t count;            /* jumps or hops, >= 1 */
    double speed;              /* run: forward speed, m/s, >= 0 */
    double yaw_rate;           /* run: rad/s, positive turning left */
    double flight_time;        /* jump, hop: s, > 0 */
    double lateral_speed;      /* run: m/s, positive to the left (v5) */
} ezr_gait_command;

#endif
