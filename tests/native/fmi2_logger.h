/* The FMI 2 logger of the test masters (master.c, fly_master.c): it formats each message, hands
   its text to the master's own on_message, and prints it to stderr as "[instance] status text". */
#ifndef TRAJMATCH_TEST_FMI2_LOGGER_H
#define TRAJMATCH_TEST_FMI2_LOGGER_H

#include <stdarg.h>
#include <stdio.h>

#include "fmi2Functions.h"

static void on_message(fmi2Status status, const char *text);

static void logger2(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                    fmi2String message, ...)
{
    (void)env; (void)category;
    char text[4096];
    va_list arguments;
    va_start(arguments, message);
    vsnprintf(text, sizeof text, message, arguments);
    va_end(arguments);
    on_message(status, text);
    fprintf(stderr, "[%s] %d %s\n", name, (int)status, text);
}

#endif
