// The shared_pours fixture's setup: the pours several tests open, made once into the folder
// given (support/shared_pours.h).
#include <exception>
#include <iostream>

#include "support/shared_pours.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: decant_shared_pours FOLDER\n";
    return 2;
  }
  try {
    decant::testing::MakeSharedPours(argv[1]);
  } catch (const std::exception& e) {
    std::cerr << "decant_shared_pours: " << e.what() << "\n";
    return 1;
  }
  std::cout << "shared pours made in " << argv[1] << "\n";
  return 0;
}
