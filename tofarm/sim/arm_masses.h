#pragma once
/// Nominal AL5D masses (docs/scene.md), kg, and where they sit: the servo model's gravity
/// droop (GravityDroop) and the physical cell's links (BuildMjcf) use the same figures.

namespace tofarm::sim {

inline constexpr double kTurretMass = 0.15;      ///< shoulder servo and turret, on the base axis
inline constexpr double kUpperArmMass = 0.12;    ///< at the middle of shoulder→elbow
inline constexpr double kElbowServoMass = 0.06;  ///< at the elbow
inline constexpr double kForearmMass = 0.05;     ///< at the middle of elbow→wrist
inline constexpr double kWristServoMass = 0.05;  ///< at the wrist
inline constexpr double kGripperMass = 0.10;     ///< halfway from the wrist to the tool centre point
inline constexpr double kFingerMass = 0.01;      ///< each finger, part of kGripperMass

}  // namespace tofarm::sim
