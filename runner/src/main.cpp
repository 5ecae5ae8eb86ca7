// SPDX-License-Identifier: MIT
#include "winnow/runner/runner.hpp"

int main(int argc, char** argv) { return winnow::runner::run({argv + 1, argv + argc}); }
