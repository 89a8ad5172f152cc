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

inline constexpr std::array<NamedRegister, 28> kDavis346Biases{{
    {"ApsOverflowLevel", 0, vdac_bias(27, 6)},
    {"ApsCas", 1, vdac_bias(21, 6)},
    {"AdcRefHigh", 2, vdac_bias(32, 7)},
    {"AdcRefLow", 3, vdac_bias(1, 7)},
    {"AdcTestVoltage", 4, vdac_bias(21, 7)},
    {"LocalBufBn", 8, n_bias(5, 164)},
    {"PadFollBn", 9, n_off(7, 215)},
    {"DiffBn", 10, n_bias(4, 39)},
    {"OnBn", 11, n_bias(5, 255)},
    {"OffBn", 12, n_bias(4, 1)},
    {"PixInvBn", 13, n_bias(5, 129)},
    {"PrBp", 14, p_bias(2, 58)},
    {"PrSFBp", 15, p_bias(1, 16)},
    {"RefrBp", 16, p_bias(4, 25)},
    {"ReadoutBufBp", 17, p_bias(6, 20)},
    {"ApsROSFBn", 18, n_bias(6, 219)},
    {"AdcCompBp", 19, p_bias(5, 20)},
    {"ColSelLowBn", 20, n_bias(0, 1)},
    {"DACBufBp", 21, p_bias(6, 60)},
    {"LcolTimeoutBn", 22, n_bias(5, 49)},
    {"AEPdBn", 23, n_bias(6, 91)},
    {"AEPuXBp", 24, p_bias(4, 80)},
    {"AEPuYBp", 25, p_bias(7, 152)},
    {"IFRefrBn", 26, n_bias(5, 255)},
    {"IFThrBn", 27, n_bias(5, 255)},
    {"BiasBuffer", 34, n_bias(5, 254)},
    {"SSP", 35, shifted_source_bias(1, 33)},
    {"SSN", 36, shifted_source_bias(1, 33)},
}};

/// The shared chip configuration, then the DAVIS346's own two registers.
inline constexpr std::array<NamedRegister, 15> kDavis346ChipConfig =
    joined(kSharedChipConfig, std::array<NamedRegister, 2>{{
                                  {"SelectGrayCounter", 143, 1},
                                  {"TestADC", 144, 0},
                              }});

inline constexpr DavisModel kDavis346b{"DAVIS346B", kChipDavis346b, 346, 260, kDavis346Biases, kDavis346ChipConfig};
inline constexpr DavisModel kDavis346a{"DAVIS346A", kChipDavis346a, 346, 260, kDavis346Biases, kDavis346ChipConfig};
inline constexpr DavisModel kDavis346c{"DAVIS346C", kChipDavis346c, 346, 260, kDavis346Biases, kDavis346ChipConfig};

}  // namespace horizon::protocol::davis
