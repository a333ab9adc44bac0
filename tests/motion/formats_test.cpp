#include <gtest/gtest.h>
TEST(Placeholder, Formats) { SUCCEED(); }
