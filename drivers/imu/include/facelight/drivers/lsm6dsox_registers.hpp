#pragma once
// ST LSM6DSOX (accel + gyro) and LIS3MDL (magnetometer) register maps, shared by the driver and the simulator.
// Sources: LSM6DSOX datasheet DS12814 rev 3, §8 (register mapping), §9 (CTRL1_XL/CTRL2_G/CTRL3_C/STATUS_REG
// fields), Table 2 (sensitivities: 0.061/0.122/0.244/0.488 mg/LSB, 8.75/17.5/35/70 mdps/LSB, temperature
// 256 LSB/°C with 0 at 25 °C); LIS3MDL datasheet DocID024204 rev 6, §7 (registers), Table 2 (6842/3421/2281/1711
// LSB/gauss), §5.1.2 (the sub-address MSB enables auto-increment on I2C). Cross-checked with ozzmaker/BerryIMU
// LIS3MDL.h.
#include <cstdint>

namespace facelight::drivers::lsm6dsox {

inline constexpr std::uint16_t kAddressLow = 0x6A;  // SA0 low
inline constexpr std::uint16_t kAddressHigh = 0x6B;
inline constexpr std::uint8_t WHO_AM_I = 0x0F;
inline constexpr std::uint8_t kWhoAmIValue = 0x6C;
inline constexpr std::uint8_t CTRL1_XL = 0x10;           // 7:4 ODR_XL, 3:2 FS_XL, 1 LPF2_XL_EN
inline constexpr std::uint8_t CTRL2_G = 0x11;            // 7:4 ODR_G, 3:2 FS_G, 1 FS_125
inline constexpr std::uint8_t CTRL3_C = 0x12;            // 7 BOOT, 6 BDU, 2 IF_INC, 0 SW_RESET
inline constexpr std::uint8_t CTRL4_C = 0x13;            // 1 LPF1_SEL_G
inline constexpr std::uint8_t CTRL6_C = 0x15;            // 2:0 FTYPE (gyro LPF1 bandwidth)
inline constexpr std::uint8_t CTRL8_XL = 0x17;           // 7:5 HPCF_XL (accel LPF2 cut-off)
inline constexpr std::uint8_t STATUS_REG = 0x1E;         // 2 TDA, 1 GDA, 0 XLDA
inline constexpr std::uint8_t OUT_TEMP_L = 0x20;         // 0x20..0x21 temp, 0x22..0x27 gyro, 0x28..0x2D accel
inline constexpr std::uint8_t kStatusToAccelBytes = 16;  // STATUS_REG .. OUTZ_H_A in one burst
inline constexpr std::uint8_t CTRL3_BDU = 0x40;
inline constexpr std::uint8_t CTRL3_IF_INC = 0x04;
inline constexpr std::uint8_t CTRL3_SW_RESET = 0x01;
inline constexpr std::uint8_t STATUS_XLDA = 0x01;
inline constexpr std::uint8_t STATUS_GDA = 0x02;
/// ODR code n (1..10) = 12.5 Hz * 2^(n-1) nominally: 12.5, 26, 52, 104, 208, 416, 833, 1666, 3332, 6667 Hz.
inline constexpr double kOdr_Hz[11] = {0, 12.5, 26, 52, 104, 208, 416, 833, 1666, 3332, 6667};
/// FS_XL code -> range g: 00 ±2, 01 ±16, 10 ±4, 11 ±8 (the codes are not in order).
inline constexpr int kAccelRangeForCode[4] = {2, 16, 4, 8};
inline constexpr double kAccelMgPerLsbForCode[4] = {0.061, 0.488, 0.122, 0.244};
/// FS_G code -> range dps: 00 250, 01 500, 10 1000, 11 2000.
inline constexpr int kGyroRangeForCode[4] = {250, 500, 1000, 2000};
inline constexpr double kGyroMdpsPerLsbForCode[4] = {8.75, 17.5, 35.0, 70.0};
inline constexpr double kTempLsbPerC = 256.0;
inline constexpr double kTempOffsetC = 25.0;

}  // namespace facelight::drivers::lsm6dsox

namespace facelight::drivers::lis3mdl {

inline constexpr std::uint16_t kAddressLow = 0x1C;  // SDO/SA1 low
inline constexpr std::uint16_t kAddressHigh = 0x1E;
inline constexpr std::uint8_t WHO_AM_I = 0x0F;
inline constexpr std::uint8_t kWhoAmIValue = 0x3D;
inline constexpr std::uint8_t CTRL_REG1 = 0x20;       // 7 TEMP_EN, 6:5 OM, 4:2 DO, 1 FAST_ODR
inline constexpr std::uint8_t CTRL_REG2 = 0x21;       // 6:5 FS, 3 REBOOT, 2 SOFT_RST
inline constexpr std::uint8_t CTRL_REG3 = 0x22;       // 1:0 MD (00 continuous, 11 power-down)
inline constexpr std::uint8_t CTRL_REG4 = 0x23;       // 3:2 OMZ, 1 BLE
inline constexpr std::uint8_t CTRL_REG5 = 0x24;       // 6 BDU
inline constexpr std::uint8_t STATUS_REG = 0x27;      // 3 ZYXDA, 7 ZYXOR
inline constexpr std::uint8_t OUT_X_L = 0x28;         // 0x28..0x2D little-endian X, Y, Z
inline constexpr std::uint8_t kAutoIncrement = 0x80;  // sub-address MSB
inline constexpr std::uint8_t kStatusToZBytes = 7;
inline constexpr std::uint8_t STATUS_ZYXDA = 0x08;
inline constexpr std::uint8_t CTRL2_SOFT_RST = 0x04;
/// FS code -> range gauss 4, 8, 12, 16 and LSB per gauss.
inline constexpr int kRangeGaussForCode[4] = {4, 8, 12, 16};
inline constexpr double kLsbPerGaussForCode[4] = {6842.0, 3421.0, 2281.0, 1711.0};
/// DO code -> rate (Hz) with FAST_ODR = 0.
inline constexpr double kDo_Hz[8] = {0.625, 1.25, 2.5, 5, 10, 20, 40, 80};
/// FAST_ODR rates by OM (operating mode): low-power 1000, medium 560, high 300, ultra-high 155 Hz.
inline constexpr double kFastOdr_Hz[4] = {1000, 560, 300, 155};
inline constexpr double kUtPerGauss = 100.0;

}  // namespace facelight::drivers::lis3mdl
