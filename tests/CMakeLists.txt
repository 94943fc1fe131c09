# End-to-end tests are added here.
