// horizon/protocol/davis346.hpp — the DAVIS346's tables: chip ids, array, biases, chip configuration.
//
// The defaults horizon writes at start-up (docs/davis-protocol.md, "The DAVIS346"): five voltage
// (VDAC) biases, eighteen coarse-fine biases (PadFollBn switched off), the buffer bias, the two
// shifted-source biases, and the chip configuration registers of module 5 (DAVIS346 numbering;
// GlobalShutter, 142, follows the APS, so it is not written). The same tables serve the
// DAVIS346A, B and C (chip ids 4, 5, 9). Freestanding, header-only, constexpr.
#pragma once

#include <array>

#include "horizon/protocol/davis_registers.hpp"

namespace horizon::protocol::davis {

inline constexpr std::uint32_t kChipDavis346a = 4, kChipDavis346b = 5, kChipDavis346c = 9;

namespace detail346 {
constexpr std::uint16_t n_bias(int coarse, int fine) noexcept { return coarse_fine_bias(coarse, fine, true); }
constexpr std::uint16_t n_off(int coarse, int fine) noexcept {
  return coarse_fine_bias(coarse, fine, true, true, false);
}
constexpr std::uint16_t p_bias(int coarse, int fine) noexcept { return coarse_fine_bias(coarse, fine, false); }
}  // namespace detail346

inline constexpr std::array<NamedRegister, 28> kDavis346Biases{{
    {"ApsOverflowLevel", 0, vdac_bias(27, 6)},
    {"ApsCas", 1, vdac_bias(21, 6)},
    {"AdcRefHigh", 2, vdac_bias(32, 7)},
    {"AdcRefLow", 3, vdac_bias(1, 7)},
    {"AdcTestVoltage", 4, vdac_bias(21, 7)},
    {"LocalBufBn", 8, detail346::n_bias(5, 164)},
    {"PadFollBn", 9, detail346::n_off(7, 215)},
    {"DiffBn", 10, detail346::n_bias(4, 39)},
    {"OnBn", 11, detail346::n_bias(5, 255)},
    {"OffBn", 12, detail346::n_bias(4, 1)},
    {"PixInvBn", 13, detail346::n_bias(5, 129)},
    {"PrBp", 14, detail346::p_bias(2, 58)},
    {"PrSFBp", 15, detail346::p_bias(1, 16)},
    {"RefrBp", 16, detail346::p_bias(4, 25)},
    {"ReadoutBufBp", 17, detail346::p_bias(6, 20)},
    {"ApsROSFBn", 18, detail346::n_bias(6, 219)},
    {"AdcCompBp", 19, detail346::p_bias(5, 20)},
    {"ColSelLowBn", 20, detail346::n_bias(0, 1)},
    {"DACBufBp", 21, detail346::p_bias(6, 60)},
    {"LcolTimeoutBn", 22, detail346::n_bias(5, 49)},
    {"AEPdBn", 23, detail346::n_bias(6, 91)},
    {"AEPuXBp", 24, detail346::p_bias(4, 80)},
    {"AEPuYBp", 25, detail346::p_bias(7, 152)},
    {"IFRefrBn", 26, detail346::n_bias(5, 255)},
    {"IFThrBn", 27, detail346::n_bias(5, 255)},
    {"BiasBuffer", 34, detail346::n_bias(5, 254)},
    {"SSP", 35, shifted_source_bias(1, 33)},
    {"SSN", 36, shifted_source_bias(1, 33)},
}};

inline constexpr std::array<NamedRegister, 15> kDavis346ChipConfig{{
    {"DigitalMux0", 128, 0},
    {"DigitalMux1", 129, 0},
    {"DigitalMux2", 130, 0},
    {"DigitalMux3", 131, 0},
    {"AnalogMux0", 132, 0},
    {"AnalogMux1", 133, 0},
    {"AnalogMux2", 134, 0},
    {"BiasMux0", 135, 0},
    {"ResetCalibNeuron", 136, 1},
    {"TypeNCalibNeuron", 137, 0},
    {"ResetTestPixel", 138, 1},
    {"AERnArow", 140, 0},
    {"UseAOut", 141, 0},
    {"SelectGrayCounter", 143, 1},
    {"TestADC", 144, 0},
}};

inline constexpr DavisModel kDavis346b{"DAVIS346B", kChipDavis346b, 346, 260, kDavis346Biases, kDavis346ChipConfig};
inline constexpr DavisModel kDavis346a{"DAVIS346A", kChipDavis346a, 346, 260, kDavis346Biases, kDavis346ChipConfig};
inline constexpr DavisModel kDavis346c{"DAVIS346C", kChipDavis346c, 346, 260, kDavis346Biases, kDavis346ChipConfig};

}  // namespace horizon::protocol::davis
