/* Floating point as the Python core computes it: every operation rounded on its
   own, no fused multiply-add. The build also passes -ffp-contract=off; this
   pragma keeps compilers that contract by default (clang) from fusing when the
   packed sources are compiled elsewhere. */
#ifndef RV_NUMERICS_H
#define RV_NUMERICS_H

#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#elif defined(_MSC_VER)
#pragma fp_contract(off)
#endif

/* Where Python raises instead of producing a number: math.sqrt(-1), math.cos(inf)
   (ValueError "math domain error") and x / 0.0 (ZeroDivisionError "float division
   by zero"). Functions that can meet them return one of these. */
enum { RV_OK = 0, RV_MATH_DOMAIN_ERROR = -1, RV_FLOAT_DIVISION_BY_ZERO = -2 };

/* math.pi, to the digits that round to the same double. */
#define RV_PI 3.14159265358979323846

#endif
