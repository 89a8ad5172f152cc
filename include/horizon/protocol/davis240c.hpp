// horizon/protocol/davis240c.hpp — the DAVIS240C's tables: chip id, array, biases, chip configuration.
//
// The defaults horizon writes at start-up (libcaer's for this chip; docs/davis-protocol.md,
// "Bias words"): 20 coarse-fine biases, the two shifted-source biases, and the chip
// configuration registers of module 5 (DAVIS240 numbering; SpecialPixelControl, 139, exists on
// the 240A/B only and GlobalShutter, 142, follows the APS, so neither is written).
// Freestanding, header-only, constexpr.
#pragma once

#include <array>

#include "horizon/protocol/davis_registers.hpp"

namespace horizon::protocol::davis {

inline constexpr std::uint32_t kChipDavis240c = 2;

inline constexpr std::array<NamedRegister, 22> kDavis240cBiases{{
    {"DiffBn", 0, n_bias(4, 39)},
    {"OnBn", 1, n_bias(5, 255)},
    {"OffBn", 2, n_bias(4, 0)},
    {"ApsCasEpc", 3, n_cascode(5, 185)},
    {"DiffCasBnc", 4, n_cascode(5, 115)},
    {"ApsROSFBn", 5, n_bias(6, 219)},
    {"LocalBufBn", 6, n_bias(5, 164)},
    {"PixInvBn", 7, n_bias(6, 144)},
    {"PrBp", 8, p_bias(2, 58)},
    {"PrSFBp", 9, p_bias(1, 16)},
    {"RefrBp", 10, p_bias(4, 25)},
    {"AEPdBn", 11, n_bias(6, 91)},
    {"LcolTimeoutBn", 12, n_bias(5, 49)},
    {"AEPuXBp", 13, p_bias(4, 80)},
    {"AEPuYBp", 14, p_bias(7, 152)},
    {"IFThrBn", 15, n_bias(5, 255)},
    {"IFRefrBn", 16, n_bias(5, 255)},
    {"PadFollBn", 17, n_bias(7, 215)},
    {"ApsOverflowLevelBn", 18, n_bias(6, 253)},
    {"BiasBuffer", 19, n_bias(5, 254)},
    {"SSP", 20, shifted_source_bias(1, 33)},
    {"SSN", 21, shifted_source_bias(1, 33)},
}};

/// The DAVIS240C writes the shared chip configuration and nothing else.
inline constexpr const std::array<NamedRegister, 13>& kDavis240cChipConfig = kSharedChipConfig;

inline constexpr DavisModel kDavis240c{"DAVIS240C", kChipDavis240c, 240, 180, kDavis240cBiases, kDavis240cChipConfig};

}  // namespace horizon::protocol::davis
