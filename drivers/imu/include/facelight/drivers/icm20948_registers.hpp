#pragma once
// TDK InvenSense ICM-20948 and AKM AK09916 register maps, shared by the driver and the simulator.
// Sources: ICM-20948 datasheet DS-000189 rev 1.3, §7 (register map, four user banks selected by REG_BANK_SEL
// 0x7F bits 5:4), §8 (register descriptions), §3.1/3.2 (sensitivity); AK09916 datasheet (AKM 016012007-E-00)
// §9 (registers, 0.15 uT/LSB, ST1.DRDY, ST2.HOFL, reading ST2 ends the data read). Cross-checked against the
// register tables in SparkFun's ICM_20948_REGISTERS.h (as copied in stanleyhuangyc/Freematics).
#include <cstdint>

namespace facelight::drivers::icm20948 {

inline constexpr std::uint16_t kAddressLow = 0x68;   // AD0 low
inline constexpr std::uint16_t kAddressHigh = 0x69;  // AD0 high
inline constexpr std::uint8_t kWhoAmIValue = 0xEA;
inline constexpr std::uint8_t REG_BANK_SEL = 0x7F;  // in every bank; bank << 4

// Bank 0
inline constexpr std::uint8_t WHO_AM_I = 0x00;
inline constexpr std::uint8_t USER_CTRL = 0x03;     // bit5 I2C_MST_EN, bit4 I2C_IF_DIS
inline constexpr std::uint8_t PWR_MGMT_1 = 0x06;    // bit7 DEVICE_RESET, bit6 SLEEP, 2:0 CLKSEL; reset 0x41
inline constexpr std::uint8_t PWR_MGMT_2 = 0x07;    // 5:3 DISABLE_ACCEL, 2:0 DISABLE_GYRO
inline constexpr std::uint8_t INT_PIN_CFG = 0x0F;   // bit1 BYPASS_EN
inline constexpr std::uint8_t INT_ENABLE_1 = 0x11;  // bit0 RAW_DATA_0_RDY_EN
inline constexpr std::uint8_t INT_STATUS_1 = 0x1A;  // bit0 RAW_DATA_0_RDY_INT, cleared on read
inline constexpr std::uint8_t ACCEL_XOUT_H = 0x2D;  // 0x2D..0x32 accel, 0x33..0x38 gyro, 0x39..0x3A temp
inline constexpr std::uint8_t kDataBytes = 14;
// Bank 2
inline constexpr std::uint8_t GYRO_SMPLRT_DIV = 0x00;     // ODR = 1.1 kHz / (1 + div)
inline constexpr std::uint8_t GYRO_CONFIG_1 = 0x01;       // 5:3 GYRO_DLPFCFG, 2:1 GYRO_FS_SEL, 0 GYRO_FCHOICE
inline constexpr std::uint8_t ACCEL_SMPLRT_DIV_1 = 0x10;  // bits 11:8 of the divider
inline constexpr std::uint8_t ACCEL_SMPLRT_DIV_2 = 0x11;  // bits 7:0; ODR = 1.125 kHz / (1 + div)
inline constexpr std::uint8_t ACCEL_CONFIG = 0x14;        // 5:3 ACCEL_DLPFCFG, 2:1 ACCEL_FS_SEL, 0 ACCEL_FCHOICE

inline constexpr std::uint8_t PWR_DEVICE_RESET = 0x80;
inline constexpr std::uint8_t PWR_SLEEP = 0x40;
inline constexpr std::uint8_t PWR_CLKSEL_AUTO = 0x01;
inline constexpr std::uint8_t INT_BYPASS_EN = 0x02;
inline constexpr std::uint8_t USER_I2C_MST_EN = 0x20;
inline constexpr std::uint8_t RAW_DATA_0_RDY = 0x01;

inline constexpr double kGyroBaseRate_Hz = 1100.0;
inline constexpr double kAccelBaseRate_Hz = 1125.0;
/// LSB per g for ACCEL_FS_SEL 0..3 (±2, ±4, ±8, ±16 g), DS-000189 Table 2.
inline constexpr double kAccelLsbPerG[4] = {16384.0, 8192.0, 4096.0, 2048.0};
/// LSB per dps for GYRO_FS_SEL 0..3 (±250, ±500, ±1000, ±2000 dps), DS-000189 Table 1.
inline constexpr double kGyroLsbPerDps[4] = {131.0, 65.5, 32.8, 16.4};
/// TEMP_degC = (TEMP_OUT - RoomTemp_Offset) / Temp_Sensitivity + 21, sensitivity 333.87 LSB/°C (§8.32).
inline constexpr double kTempLsbPerC = 333.87;
inline constexpr double kTempOffsetC = 21.0;

}  // namespace facelight::drivers::icm20948

namespace facelight::drivers::ak09916 {

inline constexpr std::uint16_t kAddress = 0x0C;
inline constexpr std::uint8_t WIA1 = 0x00;  // 0x48 (company ID)
inline constexpr std::uint8_t WIA2 = 0x01;  // 0x09 (device ID)
inline constexpr std::uint8_t kWia1Value = 0x48;
inline constexpr std::uint8_t kWia2Value = 0x09;
inline constexpr std::uint8_t ST1 = 0x10;             // bit0 DRDY, bit1 DOR
inline constexpr std::uint8_t HXL = 0x11;             // 0x11..0x16 little-endian X, Y, Z
inline constexpr std::uint8_t ST2 = 0x18;             // bit3 HOFL; reading it releases the data registers
inline constexpr std::uint8_t CNTL2 = 0x31;           // MODE[4:0]
inline constexpr std::uint8_t CNTL3 = 0x32;           // bit0 SRST
inline constexpr std::uint8_t kStatusToSt2Bytes = 9;  // ST1 .. ST2 in one burst
inline constexpr std::uint8_t ST1_DRDY = 0x01;
inline constexpr std::uint8_t ST1_DOR = 0x02;
inline constexpr std::uint8_t ST2_HOFL = 0x08;
inline constexpr double kUtPerLsb = 0.15;
inline constexpr double kRange_uT = 4912.0;
/// CNTL2 MODE values for continuous measurement 1..4.
inline constexpr std::uint8_t kModePowerDown = 0x00;
inline constexpr std::uint8_t kModeContinuous10Hz = 0x02;
inline constexpr std::uint8_t kModeContinuous20Hz = 0x04;
inline constexpr std::uint8_t kModeContinuous50Hz = 0x06;
inline constexpr std::uint8_t kModeContinuous100Hz = 0x08;

}  // namespace facelight::drivers::ak09916
