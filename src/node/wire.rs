//! Wire types: serde mirrors of the ROS 2 messages the node speaks. Field
//! order matches the `.msg` files exactly (CDR is positional); constants
//! are not on the wire. Each mirror records its ROS type and fields so a
//! test can compare it against `msg/` (see `tests/msg_mirrors.rs`).

use ros2_client::Message;
use serde::{Deserialize, Serialize};

/// The ROS name and field list of a mirrored message.
pub trait RosFields {
    /// `package/Type`.
    const ROS_TYPE: &'static str;
    /// `(field name, ROS field type)` in wire order.
    const FIELDS: &'static [(&'static str, &'static str)];
}

macro_rules! ros_message {
    ($(#[$m:meta])* $name:ident = $ros:literal { $($(#[$fm:meta])* $field:ident : $ty:ty = $rty:literal),* $(,)? }) => {
        $(#[$m])*
        #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
        pub struct $name { $($(#[$fm])* #[doc = concat!("`", $rty, " ", stringify!($field), "`")] pub $field: $ty),* }
        impl Message for $name {}
        impl RosFields for $name {
            const ROS_TYPE: &'static str = $ros;
            const FIELDS: &'static [(&'static str, &'static str)] = &[$((stringify!($field), $rty)),*];
        }
    };
}

ros_message! {
    /// `builtin_interfaces/Time`.
    Time = "builtin_interfaces/Time" { sec: i32 = "int32", nanosec: u32 = "uint32" }
}
ros_message! {
    /// `std_msgs/Header`.
    Header = "std_msgs/Header" { stamp: Time = "builtin_interfaces/Time", frame_id: String = "string" }
}
ros_message! {
    /// `geometry_msgs/Point` (metres).
    Point = "geometry_msgs/Point" { x: f64 = "float64", y: f64 = "float64", z: f64 = "float64" }
}
ros_message! {
    /// `geometry_msgs/Vector3`.
    Vector3 = "geometry_msgs/Vector3" { x: f64 = "float64", y: f64 = "float64", z: f64 = "float64" }
}
ros_message! {
    /// `geometry_msgs/Quaternion`.
    Quaternion = "geometry_msgs/Quaternion" { x: f64 = "float64", y: f64 = "float64", z: f64 = "float64", w: f64 = "float64" }
}
ros_message! {
    /// `geometry_msgs/Pose`.
    Pose = "geometry_msgs/Pose" { position: Point = "geometry_msgs/Point", orientation: Quaternion = "geometry_msgs/Quaternion" }
}
ros_message! {
    /// `geometry_msgs/PoseStamped`.
    PoseStamped = "geometry_msgs/PoseStamped" { header: Header = "std_msgs/Header", pose: Pose = "geometry_msgs/Pose" }
}
ros_message! {
    /// `geometry_msgs/Wrench` (N, N·m).
    Wrench = "geometry_msgs/Wrench" { force: Vector3 = "geometry_msgs/Vector3", torque: Vector3 = "geometry_msgs/Vector3" }
}
ros_message! {
    /// `geometry_msgs/WrenchStamped`.
    WrenchStamped = "geometry_msgs/WrenchStamped" { header: Header = "std_msgs/Header", wrench: Wrench = "geometry_msgs/Wrench" }
}
ros_message! {
    /// `geometry_msgs/Transform` (metres, unit quaternion).
    Transform = "geometry_msgs/Transform" { translation: Vector3 = "geometry_msgs/Vector3", rotation: Quaternion = "geometry_msgs/Quaternion" }
}
ros_message! {
    /// `geometry_msgs/TransformStamped`: frame `child_frame_id`'s pose in
    /// `header.frame_id`.
    TransformStamped = "geometry_msgs/TransformStamped" {
        header: Header = "std_msgs/Header",
        child_frame_id: String = "string",
        transform: Transform = "geometry_msgs/Transform",
    }
}
ros_message! {
    /// `tf2_msgs/TFMessage` (`/tf`, `/tf_static`).
    TFMessage = "tf2_msgs/TFMessage" { transforms: Vec<TransformStamped> = "geometry_msgs/TransformStamped[]" }
}
ros_message! {
    /// `pmf_msgs/Element`.
    Element = "pmf_msgs/Element" {
        id: String = "string",
        object_id: String = "string",
        kind: u8 = "uint8",
        position: Point = "geometry_msgs/Point",
        direction: Vector3 = "geometry_msgs/Vector3",
    }
}
ros_message! {
    /// `pmf_msgs/FixedObject`.
    FixedObject = "pmf_msgs/FixedObject" { id: String = "string", pose: Pose = "geometry_msgs/Pose" }
}
ros_message! {
    /// `pmf_msgs/Constraint`.
    Constraint = "pmf_msgs/Constraint" {
        relation: u8 = "uint8",
        mobile_element: String = "string",
        fixed_element: String = "string",
        value: f64 = "float64",
        sense: u8 = "uint8",
        side: u8 = "uint8",
    }
}
ros_message! {
    /// `pmf_msgs/Task`.
    Task = "pmf_msgs/Task" {
        name: String = "string",
        mobile_object: String = "string",
        mobile_elements: Vec<Element> = "pmf_msgs/Element[]",
        fixed_objects: Vec<FixedObject> = "pmf_msgs/FixedObject[]",
        fixed_elements: Vec<Element> = "pmf_msgs/Element[]",
        constraints: Vec<Constraint> = "pmf_msgs/Constraint[]",
        has_reference: bool = "bool",
        reference: Pose = "geometry_msgs/Pose",
        mobile_objects: Vec<String> = "string[]",
        mobile_references: Vec<Pose> = "geometry_msgs/Pose[]",
    }
}
ros_message! {
    /// `pmf_msgs/Choice`: one node of a multi-object solve's tree.
    Choice = "pmf_msgs/Choice" {
        parent: i32 = "int32",
        object: String = "string",
        index: u32 = "uint32",
        solution: Solution = "pmf_msgs/Solution",
    }
}
ros_message! {
    /// `pmf_msgs/FreeParameter`.
    FreeParameter = "pmf_msgs/FreeParameter" {
        name: String = "string",
        unit: String = "string",
        lower: Vec<f64> = "float64[]",
        upper: Vec<f64> = "float64[]",
    }
}
ros_message! {
    /// `pmf_msgs/Solution`.
    Solution = "pmf_msgs/Solution" {
        status: u8 = "uint8",
        dof: u32 = "uint32",
        pose: Pose = "geometry_msgs/Pose",
        rotation: String = "string",
        translation: String = "string",
        locus: String = "string",
        method: String = "string",
        parameters: Vec<FreeParameter> = "pmf_msgs/FreeParameter[]",
        representative_parameters: Vec<f64> = "float64[]",
        residual: f64 = "float64",
        redundant: Vec<u32> = "uint32[]",
        samples: Vec<Pose> = "geometry_msgs/Pose[]",
    }
}
ros_message! {
    /// `pmf_msgs/GuidanceStatus`.
    GuidanceStatus = "pmf_msgs/GuidanceStatus" {
        header: Header = "std_msgs/Header",
        state: u8 = "uint8",
        state_text: String = "string",
        task_name: String = "string",
        branch: u32 = "uint32",
        dof: u32 = "uint32",
        distance: f64 = "float64",
        angle: f64 = "float64",
        lag_distance: f64 = "float64",
        lag_angle: f64 = "float64",
        period_mean: f64 = "float64",
        period_max: f64 = "float64",
        period_p50: f64 = "float64",
        period_p99: f64 = "float64",
        overruns: u64 = "uint64",
        ticks: u64 = "uint64",
        dropped_inputs: u64 = "uint64",
        tank_energy: f64 = "float64",
        stiffness_limit: f64 = "float64",
        tf_problems: Vec<String> = "string[]",
        parameter_names: Vec<String> = "string[]",
        parameters: Vec<f64> = "float64[]",
    }
}
ros_message! {
    /// `pmf_msgs/Solve` request.
    SolveRequest = "pmf_msgs/Solve_Request" {
        task: Task = "pmf_msgs/Task",
        samples: u32 = "uint32",
        sample_span: f64 = "float64",
    }
}
ros_message! {
    /// `pmf_msgs/Solve` response.
    SolveResponse = "pmf_msgs/Solve_Response" {
        code: u8 = "uint8",
        message: String = "string",
        status: u8 = "uint8",
        complete: bool = "bool",
        dof: u32 = "uint32",
        solutions: Vec<Solution> = "pmf_msgs/Solution[]",
        conflicting: Vec<u32> = "uint32[]",
        diagnoses: Vec<String> = "string[]",
        order: Vec<String> = "string[]",
        choices: Vec<Choice> = "pmf_msgs/Choice[]",
    }
}
ros_message! {
    /// `pmf_msgs/SetTask` request.
    SetTaskRequest = "pmf_msgs/SetTask_Request" {
        task: Task = "pmf_msgs/Task",
        selection: u8 = "uint8",
        branch_index: u32 = "uint32",
    }
}
ros_message! {
    /// `pmf_msgs/SetTask` response.
    SetTaskResponse = "pmf_msgs/SetTask_Response" {
        code: u8 = "uint8",
        message: String = "string",
        branch: u32 = "uint32",
        solution_count: u32 = "uint32",
        solution: Solution = "pmf_msgs/Solution",
    }
}
ros_message! {
    /// `pmf_msgs/Instance` request.
    InstanceRequest = "pmf_msgs/Instance_Request" { parameters: Vec<f64> = "float64[]" }
}
ros_message! {
    /// `pmf_msgs/Instance` response.
    InstanceResponse = "pmf_msgs/Instance_Response" {
        code: u8 = "uint8",
        message: String = "string",
        free_parameters: Vec<FreeParameter> = "pmf_msgs/FreeParameter[]",
        parameters: Vec<f64> = "float64[]",
        knob_lower: Vec<f64> = "float64[]",
        knob_upper: Vec<f64> = "float64[]",
        pose: Pose = "geometry_msgs/Pose",
        tool_pose: Pose = "geometry_msgs/Pose",
    }
}
ros_message! {
    /// `pmf_msgs/Project` request.
    ProjectRequest = "pmf_msgs/Project_Request" { pose: Pose = "geometry_msgs/Pose", is_tool_pose: bool = "bool" }
}
ros_message! {
    /// `pmf_msgs/Project` response.
    ProjectResponse = "pmf_msgs/Project_Response" {
        code: u8 = "uint8",
        message: String = "string",
        free_parameters: Vec<FreeParameter> = "pmf_msgs/FreeParameter[]",
        parameters: Vec<f64> = "float64[]",
        knob_lower: Vec<f64> = "float64[]",
        knob_upper: Vec<f64> = "float64[]",
        pose: Pose = "geometry_msgs/Pose",
        tool_pose: Pose = "geometry_msgs/Pose",
        distance: f64 = "float64",
        angle: f64 = "float64",
    }
}
ros_message! {
    /// `pmf_msgs/SequenceStep`.
    SequenceStep = "pmf_msgs/SequenceStep" {
        task: Task = "pmf_msgs/Task",
        advance: u8 = "uint8",
        tolerance_m: f64 = "float64",
        tolerance_rad: f64 = "float64",
        dwell_s: f64 = "float64",
    }
}
ros_message! {
    /// `pmf_msgs/FollowSequence` goal.
    FollowSequenceGoal = "pmf_msgs/FollowSequence_Goal" {
        sequence_file: String = "string",
        steps: Vec<SequenceStep> = "pmf_msgs/SequenceStep[]",
    }
}
ros_message! {
    /// `pmf_msgs/FollowSequence` result.
    FollowSequenceResult = "pmf_msgs/FollowSequence_Result" {
        code: u8 = "uint8",
        message: String = "string",
        steps_completed: u32 = "uint32",
        reached: Vec<Pose> = "geometry_msgs/Pose[]",
    }
}
ros_message! {
    /// `pmf_msgs/FollowSequence` feedback.
    FollowSequenceFeedback = "pmf_msgs/FollowSequence_Feedback" {
        step: u32 = "uint32",
        step_count: u32 = "uint32",
        dof: u32 = "uint32",
        distance: f64 = "float64",
        angle: f64 = "float64",
        dwell: f64 = "float64",
        state: u8 = "uint8",
        state_text: String = "string",
    }
}
ros_message! {
    /// `std_srvs/Trigger` request (an empty message carries one byte).
    TriggerRequest = "std_srvs/Trigger_Request" { structure_needs_at_least_one_member: u8 = "uint8" }
}
ros_message! {
    /// `std_srvs/Trigger` response.
    TriggerResponse = "std_srvs/Trigger_Response" { success: bool = "bool", message: String = "string" }
}
ros_message! {
    /// `rosgraph_msgs/Clock`: the simulation time (`use_sim_time`).
    Clock = "rosgraph_msgs/Clock" { clock: Time = "builtin_interfaces/Time" }
}
ros_message! {
    /// `std_msgs/Bool`.
    Bool = "std_msgs/Bool" { data: bool = "bool" }
}
ros_message! {
    /// `std_srvs/SetBool` request.
    SetBoolRequest = "std_srvs/SetBool_Request" { data: bool = "bool" }
}
ros_message! {
    /// `std_srvs/SetBool` response.
    SetBoolResponse = "std_srvs/SetBool_Response" { success: bool = "bool", message: String = "string" }
}
ros_message! {
    /// `diagnostic_msgs/KeyValue`.
    KeyValue = "diagnostic_msgs/KeyValue" { key: String = "string", value: String = "string" }
}
ros_message! {
    /// `diagnostic_msgs/DiagnosticStatus`.
    DiagnosticStatus = "diagnostic_msgs/DiagnosticStatus" {
        level: u8 = "byte",
        name: String = "string",
        message: String = "string",
        hardware_id: String = "string",
        values: Vec<KeyValue> = "diagnostic_msgs/KeyValue[]",
    }
}
ros_message! {
    /// `diagnostic_msgs/DiagnosticArray`.
    DiagnosticArray = "diagnostic_msgs/DiagnosticArray" {
        header: Header = "std_msgs/Header",
        status: Vec<DiagnosticStatus> = "diagnostic_msgs/DiagnosticStatus[]",
    }
}

ros_message! {
    /// `builtin_interfaces/Duration`.
    Duration = "builtin_interfaces/Duration" { sec: i32 = "int32", nanosec: u32 = "uint32" }
}
ros_message! {
    /// `std_msgs/ColorRGBA`.
    ColorRGBA = "std_msgs/ColorRGBA" { r: f32 = "float32", g: f32 = "float32", b: f32 = "float32", a: f32 = "float32" }
}
ros_message! {
    /// `sensor_msgs/CompressedImage`.
    CompressedImage = "sensor_msgs/CompressedImage" {
        header: Header = "std_msgs/Header",
        format: String = "string",
        data: Vec<u8> = "uint8[]",
    }
}
ros_message! {
    /// `visualization_msgs/UVCoordinate`.
    UVCoordinate = "visualization_msgs/UVCoordinate" { u: f32 = "float32", v: f32 = "float32" }
}
ros_message! {
    /// `visualization_msgs/MeshFile`.
    MeshFile = "visualization_msgs/MeshFile" { filename: String = "string", data: Vec<u8> = "uint8[]" }
}
ros_message! {
    /// `visualization_msgs/Marker` (Jazzy).
    Marker = "visualization_msgs/Marker" {
        header: Header = "std_msgs/Header",
        ns: String = "string",
        id: i32 = "int32",
        r#type: i32 = "int32",
        action: i32 = "int32",
        pose: Pose = "geometry_msgs/Pose",
        scale: Vector3 = "geometry_msgs/Vector3",
        color: ColorRGBA = "std_msgs/ColorRGBA",
        lifetime: Duration = "builtin_interfaces/Duration",
        frame_locked: bool = "bool",
        points: Vec<Point> = "geometry_msgs/Point[]",
        colors: Vec<ColorRGBA> = "std_msgs/ColorRGBA[]",
        texture_resource: String = "string",
        texture: CompressedImage = "sensor_msgs/CompressedImage",
        uv_coordinates: Vec<UVCoordinate> = "visualization_msgs/UVCoordinate[]",
        text: String = "string",
        mesh_resource: String = "string",
        mesh_file: MeshFile = "visualization_msgs/MeshFile",
        mesh_use_embedded_materials: bool = "bool",
    }
}
ros_message! {
    /// `visualization_msgs/MarkerArray`.
    MarkerArray = "visualization_msgs/MarkerArray" { markers: Vec<Marker> = "visualization_msgs/Marker[]" }
}

/// Every mirror, for the field-order test: `(ROS type, fields)`.
pub fn all_mirrors() -> Vec<(&'static str, &'static [(&'static str, &'static str)])> {
    macro_rules! list { ($($t:ty),*) => { vec![$((<$t>::ROS_TYPE, <$t>::FIELDS)),*] } }
    list!(
        Time,
        Clock,
        Header,
        Point,
        Vector3,
        Quaternion,
        Pose,
        PoseStamped,
        Wrench,
        WrenchStamped,
        Transform,
        TransformStamped,
        TFMessage,
        Element,
        FixedObject,
        Constraint,
        Task,
        FreeParameter,
        Solution,
        Choice,
        GuidanceStatus,
        SolveRequest,
        SolveResponse,
        SetTaskRequest,
        SetTaskResponse,
        InstanceRequest,
        InstanceResponse,
        ProjectRequest,
        ProjectResponse,
        SequenceStep,
        FollowSequenceGoal,
        FollowSequenceResult,
        FollowSequenceFeedback,
        TriggerRequest,
        TriggerResponse,
        SetBoolRequest,
        SetBoolResponse,
        KeyValue,
        DiagnosticStatus,
        DiagnosticArray,
        Duration,
        ColorRGBA,
        CompressedImage,
        UVCoordinate,
        MeshFile,
        Marker,
        MarkerArray
    )
}
