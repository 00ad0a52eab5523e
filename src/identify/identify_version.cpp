// Library marker: identification (Ceres) sources live beside this file.
#include "pneutune/version.h"
