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

namespace detail {
constexpr std::uint16_t n_bias(int coarse, int fine) noexcept { return coarse_fine_bias(coarse, fine, true); }
constexpr std::uint16_t n_cascode(int coarse, int fine) noexcept { return coarse_fine_bias(coarse, fine, true, false); }
constexpr std::uint16_t p_bias(int coarse, int fine) noexcept { return coarse_fine_bias(coarse, fine, false); }
}  // namespace detail

inline constexpr std::array<NamedRegister, 22> kDavis240cBiases{{
    {"DiffBn", 0, detail::n_bias(4, 39)},
    {"OnBn", 1, detail::n_bias(5, 255)},
    {"OffBn", 2, detail::n_bias(4, 0)},
    {"ApsCasEpc", 3, detail::n_cascode(5, 185)},
    {"DiffCasBnc", 4, detail::n_cascode(5, 115)},
    {"ApsROSFBn", 5, detail::n_bias(6, 219)},
    {"LocalBufBn", 6, detail::n_bias(5, 164)},
    {"PixInvBn", 7, detail::n_bias(6, 144)},
    {"PrBp", 8, detail::p_bias(2, 58)},
    {"PrSFBp", 9, detail::p_bias(1, 16)},
    {"RefrBp", 10, detail::p_bias(4, 25)},
    {"AEPdBn", 11, detail::n_bias(6, 91)},
    {"LcolTimeoutBn", 12, detail::n_bias(5, 49)},
    {"AEPuXBp", 13, detail::p_bias(4, 80)},
    {"AEPuYBp", 14, detail::p_bias(7, 152)},
    {"IFThrBn", 15, detail::n_bias(5, 255)},
    {"IFRefrBn", 16, detail::n_bias(5, 255)},
    {"PadFollBn", 17, detail::n_bias(7, 215)},
    {"ApsOverflowLevelBn", 18, detail::n_bias(6, 253)},
    {"BiasBuffer", 19, detail::n_bias(5, 254)},
    {"SSP", 20, shifted_source_bias(1, 33)},
    {"SSN", 21, shifted_source_bias(1, 33)},
}};

inline constexpr std::array<NamedRegister, 13> kDavis240cChipConfig{{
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
}};

inline constexpr DavisModel kDavis240c{"DAVIS240C", kChipDavis240c, 240, 180, kDavis240cBiases, kDavis240cChipConfig};

}  // namespace horizon::protocol::davis
