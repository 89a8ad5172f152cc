// STM32F405 vector table and reset handler: copy .data, zero .bss, run
// static constructors, call main(). Unused vectors trap in Default_Handler,
// where the IWDG resets the chip on silicon.
#include <cstdint>

extern "C" {
extern std::uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
using InitFn = void (*)();
extern InitFn __init_array_start[], __init_array_end[];
int main();
void Reset_Handler();
void Default_Handler();
void SysTick_Handler();
void USART1_IRQHandler();
}

namespace {

constexpr int kIrqCount = 82;  // STM32F405 IRQ 0..81

struct VectorTable {
  const void* initial_sp;
  InitFn handlers[15 + kIrqCount];
};

constexpr VectorTable make_vectors() {
  VectorTable v{&_estack, {}};
  for (auto& h : v.handlers) {
    h = Default_Handler;
  }
  v.handlers[0] = Reset_Handler;     // exception 1
  v.handlers[14] = SysTick_Handler;  // exception 15
  v.handlers[15 + 37] = USART1_IRQHandler;
  return v;
}

}  // namespace

__attribute__((section(".isr_vector"), used)) const VectorTable g_vector_table = make_vectors();

extern "C" void Default_Handler() {
  for (;;) {
  }
}

extern "C" void Reset_Handler() {
  const std::uint32_t* src = &_sidata;
  for (std::uint32_t* dst = &_sdata; dst < &_edata;) {
    *dst++ = *src++;
  }
  for (std::uint32_t* dst = &_sbss; dst < &_ebss;) {
    *dst++ = 0;
  }
  for (InitFn* f = __init_array_start; f < __init_array_end; ++f) {
    (*f)();
  }
  (void)main();
  for (;;) {
  }
}
