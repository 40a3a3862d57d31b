dlppf_test(ppf_test SOURCES ppf_test.cc DEPS dlppf_ppf dlppf_objects)
